from glob import glob

from setuptools import find_packages, setup

PACKAGE = "arm_control"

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
    description="Gain design, LQR-PID, gravity feedforward, reference trajectories and their nodes.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "lqr_pid = arm_control.lqr_pid_node:main",
            "feedforward = arm_control.feedforward_node:main",
            "reference = arm_control.reference_node:main"
        ],
    },
)
