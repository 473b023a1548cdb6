from setuptools import find_packages, setup

PACKAGE = "arm_devtools"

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
    description="Developer tools: arm bench and its floors, the mutation runner, the results page.",
    license="Apache-2.0",
    entry_points={
        # `arm bench` (arm_bringup.cli finds the subcommands of other packages here).
        "arm.commands": ["bench = arm_devtools.bench:main"],
    },
)
