"""ament_python package dlgp_description (installable with pip or colcon)."""

from setuptools import find_packages, setup

PACKAGE = "dlgp_description"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={PACKAGE: ["data/*.json"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="D-LGP stack developers",
    maintainer_email="dlgp@example.org",
    description="The Franka Panda as the stack describes it",
    license="MIT",
)
