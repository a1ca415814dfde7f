"""ament_python package dlgp_control (installable with pip or colcon)."""

from setuptools import find_packages, setup

PACKAGE = "dlgp_control"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", ["config/control_node.yaml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="D-LGP stack developers",
    maintainer_email="dlgp@example.org",
    description="Operational-space control of the Panda on Pinocchio, tracking object-centric targets",
    license="MIT",
    entry_points={
        "console_scripts": [
            "control_node = dlgp_control.control_node:main",
        ]
    },
)
