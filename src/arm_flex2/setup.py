from glob import glob

from setuptools import find_packages, setup

PACKAGE = "arm_flex2"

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
    description="flex2: the 2-DOF flexible-joint arm with DC motors (Pereira, 2022): model, plant, LQR-PID design, gravity feedforward, references, report and studies, and its System.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [],
        # The framework finds the system here (arm_common.system): nothing else lists it.
        "arm.systems": ["flex2 = arm_flex2.system:SYSTEM"],
    },
)
