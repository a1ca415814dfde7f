"""ament_python package dlgp_perception (installable with pip or colcon)."""

from setuptools import find_packages, setup

PACKAGE = "dlgp_perception"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", ["config/perception_node.yaml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="D-LGP stack developers",
    maintainer_email="dlgp@example.org",
    description="ArUco block pose estimation from the camera",
    license="MIT",
    entry_points={
        "console_scripts": [
            "perception_node = dlgp_perception.perception_node:main",
        ]
    },
)
