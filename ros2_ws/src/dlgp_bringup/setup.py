"""ament_python package dlgp_bringup (installable with pip or colcon)."""

from setuptools import find_packages, setup

PACKAGE = "dlgp_bringup"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/launch", ["launch/dlgp.launch.py"]),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="D-LGP stack developers",
    maintainer_email="dlgp@example.org",
    description="Starting, watching and recording the stack's graph",
    license="MIT",
    entry_points={
        "console_scripts": [
            "dlgp = dlgp_bringup.cli:main",
            "dlgp-record = dlgp_bringup.record:main",
        ],
    },
)
