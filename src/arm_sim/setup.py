from glob import glob

from setuptools import find_packages, setup

PACKAGE = "arm_sim"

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
    description="Plant models (flex2, rrr, rpp), stiff integration and the lockstep simulator node.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "sim = arm_sim.sim_node:main"
        ],
    },
)
