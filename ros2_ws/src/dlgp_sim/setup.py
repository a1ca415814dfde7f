"""ament_python package dlgp_sim (installable with pip or colcon)."""

from setuptools import find_packages, setup

PACKAGE = "dlgp_sim"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", ["config/sim_node.yaml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="D-LGP stack developers",
    maintainer_email="dlgp@example.org",
    description="MuJoCo simulation of the tabletop: Franka Panda, ArUco blocks, hook, camera, disturbances",
    license="MIT",
    entry_points={
        "console_scripts": [
            "sim_node = dlgp_sim.sim_node:main",
        ],
    },
)
