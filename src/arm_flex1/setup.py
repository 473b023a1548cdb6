from glob import glob

from setuptools import find_packages, setup

PACKAGE = "arm_flex1"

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
    description="flex1: the single-link flexible-joint arm (Spong's model), its LQR with gravity feedforward, "
                "and its System.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "flex1_controller = arm_flex1.controller_node:main",
        ],
        # The framework finds the system here (arm_common.system): nothing else lists it.
        "arm.systems": ["flex1 = arm_flex1.system:SYSTEM"],
    },
)
