from glob import glob

from setuptools import find_packages, setup

PACKAGE = "arm_motor_drive"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    description="The current driver: composes commands, validates and limits them, watchdog.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "current_driver = arm_motor_drive.current_driver_node:main"
        ],
    },
)
