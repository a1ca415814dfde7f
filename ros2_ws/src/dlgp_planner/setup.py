"""ament_python package of the D-LGP planner (installable with pip or colcon)."""

from setuptools import find_packages, setup

PACKAGE = "dlgp_planner"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", ["config/planner_node.yaml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="D-LGP stack developers",
    maintainer_email="dlgp@example.org",
    description="Target-centric LGP planner (D-LGP) and the benchmark problems",
    license="MIT",
    entry_points={
        "console_scripts": [
            "dlgp-gen = dlgp_planner.cli.gen:main",
            "dlgp-plan = dlgp_planner.cli.plan:main",
            "dlgp-validate = dlgp_planner.cli.validate:main",
            "planner_node = dlgp_planner.planner_node:main",
        ],
    },
)
