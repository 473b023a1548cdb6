from setuptools import find_packages, setup

PACKAGE = "arm_models"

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
    description="The arm models without ROS: flex2, rrr and rpp equations, parameters and their discrete plants.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [],
    },
)
