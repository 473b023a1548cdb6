from glob import glob

from setuptools import find_packages, setup

PACKAGE = "arm_urdf"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/urdf", glob("urdf/*.urdf")),
        (f"share/{PACKAGE}/scenarios", glob("scenarios/*.yaml") + glob("scenarios/*.csv")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    description="Arms from URDF files: the description with its motors and elastic transmissions, the model "
                "(Pinocchio), and the simulator's plant.",
    license="Apache-2.0",
    entry_points={
        # The framework finds the system here (arm_common.system): nothing else lists it.
        "arm.systems": ["urdf = arm_urdf.system:SYSTEM"],
    },
)
