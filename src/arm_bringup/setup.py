from glob import glob

from setuptools import find_packages, setup

PACKAGE = "arm_bringup"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/launch", glob("launch/*.launch.py") + glob("launch/*.launch.xml")
         + glob("launch/*.launch.yaml")),
        (f"share/{PACKAGE}/params/flex2-point", glob("params/flex2-point/*.yaml")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    description="The arm command, the process launcher, layouts and containers, sweeps, launch files.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "arm = arm_bringup.cli:main",
            "composed = arm_bringup.composed:main",
            "foxglove_bridge = arm_bringup.foxglove_bridge:main"
        ],
    },
)
