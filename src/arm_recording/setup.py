from setuptools import find_packages, setup

PACKAGE = "arm_recording"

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
    description="The MCAP recorder node, the rosbag2-compatible bag writer and reader, and reindexing.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": ["recorder = arm_recording.recorder_node:main"],
    },
)
