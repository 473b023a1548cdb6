from glob import glob

from setuptools import find_packages, setup

PACKAGE = "arm_rrr"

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
    description="rrr: the 3-DOF planar redundant arm on a square path (de Oliveira, 2022): model, plant, redundancy planning, computed torque and its nodes, report, and its System.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "rrr_reference = arm_rrr.reference_node:main",
            "rrr_controller = arm_rrr.controller_node:main",
        ],
        # The framework finds the system here (arm_common.system): nothing else lists it.
        "arm.systems": ["rrr = arm_rrr.system:SYSTEM"],
    },
)
