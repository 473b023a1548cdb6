from glob import glob

from setuptools import find_packages, setup

PACKAGE = "arm_rpp"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/scenarios", glob("scenarios/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    description="rpp: the cylindrical RPP arm (Batista et al.): model, plant, PID forms and per-joint LQR and their nodes, report, and its System.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "rpp_reference = arm_rpp.reference_node:main",
            "rpp_controller = arm_rpp.controller_node:main",
        ],
        # The framework finds the system here (arm_common.system): nothing else lists it.
        "arm.systems": ["rpp = arm_rpp.system:SYSTEM"],
    },
)
