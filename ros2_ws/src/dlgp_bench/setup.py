"""ament_python package dlgp_bench (installable with pip or colcon)."""

from setuptools import find_packages, setup

PACKAGE = "dlgp_bench"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={PACKAGE: ["tables/data/*.csv"]},
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    maintainer="D-LGP stack developers",
    maintainer_email="dlgp@example.org",
    description="Benchmarks and runners of the stack",
    license="MIT",
    entry_points={
        "console_scripts": [
            "dlgp-bag-fixture = dlgp_bench.bag_fixture:main",
            "dlgp-bench = dlgp_bench.tables.cli:main",
            "dlgp-control-bench = dlgp_bench.control.bench:main",
            "dlgp-dts-bench = dlgp_bench.dts_bench:main",
            "dlgp-execute = dlgp_bench.execute:main",
            "dlgp-execute-bench = dlgp_bench.execute_bench:main",
            "dlgp-fault-bench = dlgp_bench.faults.bench:main",
            "dlgp-fullopt-bench = dlgp_bench.fullopt_bench:main",
            "dlgp-loop-bench = dlgp_bench.loop.bench:main",
            "dlgp-outside-gen = dlgp_bench.outside_generator:main",
            "dlgp-perception-bench = dlgp_bench.perception.bench:main",
            "dlgp-perception-replay = dlgp_bench.perception.replay:main",
            "dlgp-planner-cycle-bench = dlgp_bench.planner.cycle_bench:main",
            "dlgp-arm-clearance-map = dlgp_bench.arm_clearance_map:main",
            "dlgp-reach-map = dlgp_bench.reach_map:main",
            "dlgp-rules-cost = dlgp_bench.planner.rules_cost:main",
            "dlgp-sim-bench = dlgp_bench.sim.bench:main",
        ],
    },
)
