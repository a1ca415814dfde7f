"""ament_python package dlgp_interfaces (installable with pip or colcon)."""

from setuptools import find_packages, setup

PACKAGE = "dlgp_interfaces"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={PACKAGE: ["schemas/*.json", "problems/*.json"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="D-LGP stack developers",
    maintainer_email="dlgp@example.org",
    description="The stack's contracts",
    license="MIT",
)
