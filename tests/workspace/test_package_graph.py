"""The packages meet only through their contracts: the real import graph, checked against every
``package.xml`` and against the layering of docs/architecture.md.

Every ``import`` and ``from ... import`` of a package's sources (at module level or inside functions) is
read with :mod:`ast`; no module is executed.
"""

from __future__ import annotations

import ast
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[2] / "ros2_ws" / "src"
PACKAGES = sorted(p.name for p in SRC.iterdir() if (p / "package.xml").is_file())

#: What each package may import of the stack (docs/architecture.md). The robot description is the
#: leaf, the contracts read it (the hand's opening, the arm's reach); the runtime packages read only
#: those two; the bench reads everything.
ALLOWED: dict[str, set[str]] = {
    "dlgp_interfaces": {"dlgp_description"},
    "dlgp_description": set(),
    # the launcher reads problems, documents and block poses through the contracts
    "dlgp_bringup": {"dlgp_interfaces"},
    "dlgp_planner": {"dlgp_interfaces", "dlgp_description"},
    "dlgp_sim": {"dlgp_interfaces", "dlgp_description"},
    "dlgp_perception": {"dlgp_interfaces", "dlgp_description"},
    "dlgp_control": {"dlgp_interfaces", "dlgp_description"},
    "dlgp_bench": set(PACKAGES) - {"dlgp_bench"},
}
#: ROS packages: an import of one is an exec_depend of the same name.
ROS_PACKAGES = {
    "rclpy",
    "std_msgs",
    "sensor_msgs",
    "geometry_msgs",
    "visualization_msgs",
    "rosgraph_msgs",
    "builtin_interfaces",
    "diagnostic_msgs",
    "rcl_interfaces",
}
#: Python distributions and their rosdep keys (``-pip`` keys where rosdep has no system package).
THIRD_PARTY = {
    "numpy": "python3-numpy",
    "scipy": "python3-scipy",
    "cv2": "python3-opencv",
    "jsonschema": "python3-jsonschema",
    "matplotlib": "python3-matplotlib",
    "yaml": "python3-yaml",
    "PIL": "python3-pil",
    "pinocchio": "pinocchio",
    "mujoco": "python3-mujoco-pip",
    "cvxpy": "python3-cvxpy-pip",
    "pyscipopt": "python3-pyscipopt-pip",
    "gurobipy": "python3-gurobipy-pip",
    "highspy": "python3-highspy-pip",
    "casadi": "python3-casadi-pip",
    "imageio": "python3-imageio",
    "imageio_ffmpeg": "python3-imageio-ffmpeg-pip",
    "rosbags": "python3-rosbags-pip",
    "example_robot_data": "example-robot-data",
}

#: Dependencies on files rather than modules: the description reads the URDF of example-robot-data.
DATA_DEPENDS = {"dlgp_description": {"example-robot-data"}}


def imported_top_levels(package: str) -> set[str]:
    """Top-level names of every module that the sources of ``package`` import (relative imports aside)."""
    names: set[str] = set()
    for path in (SRC / package / package).rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                names.update(alias.name.split(".")[0] for alias in node.names)
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names.add(node.module.split(".")[0])
    return names - {package}


def exec_depends(package: str) -> set[str]:
    root = ET.parse(SRC / package / "package.xml").getroot()
    return {str(e.text).strip() for e in root.iter("exec_depend")}


def test_the_workspace_has_the_documented_packages() -> None:
    assert set(PACKAGES) == set(ALLOWED)


@pytest.mark.parametrize("package", PACKAGES)
def test_imports_of_the_stack_follow_the_layers_and_package_xml(package: str) -> None:
    stack = {name for name in imported_top_levels(package) if name.startswith("dlgp_")}
    assert stack <= ALLOWED[package], f"{package} imports {sorted(stack - ALLOWED[package])}"
    declared = {d for d in exec_depends(package) if d.startswith("dlgp_")}
    assert declared == stack, (
        f"package.xml of {package}: declares {sorted(declared)}, imports {sorted(stack)}"
    )


@pytest.mark.parametrize("package", PACKAGES)
def test_ros_and_python_dependencies_are_declared(package: str) -> None:
    imported = imported_top_levels(package)
    declared = exec_depends(package)
    ros = imported & ROS_PACKAGES
    assert declared & ROS_PACKAGES == ros, f"{package}: ROS packages declared != imported ({sorted(ros)})"
    stdlib = set(sys.stdlib_module_names) | {"__future__"}
    unknown = {n for n in imported if n not in stdlib and n not in ROS_PACKAGES and not n.startswith("dlgp_")}
    unmapped = unknown - set(THIRD_PARTY)
    assert not unmapped, f"{package} imports {sorted(unmapped)}: add its rosdep key to THIRD_PARTY"
    keys = {THIRD_PARTY[n] for n in unknown} | DATA_DEPENDS.get(package, set())
    assert keys <= declared, f"{package}: undeclared {sorted(keys - declared)}"
    extra = declared - keys - ROS_PACKAGES - {d for d in declared if d.startswith("dlgp_")}
    assert not extra, f"{package} declares what it does not use: {sorted(extra)}"


def test_runtime_nodes_do_not_import_the_simulator() -> None:
    """control_node runs on a real Franka, perception on a real camera: neither loads MuJoCo."""
    assert "mujoco" not in imported_top_levels("dlgp_control")
    assert "mujoco" not in imported_top_levels("dlgp_perception")


ROS_CLIENT = {"rclpy", "rcl_interfaces"}


@pytest.mark.parametrize("package", ["dlgp_planner", "dlgp_sim", "dlgp_perception", "dlgp_control"])
def test_only_the_node_modules_of_the_runtime_packages_import_rclpy(package: str) -> None:
    """Each node is a thin adapter over a ROS-free core (docs/architecture.md)."""
    offenders = []
    for path in (SRC / package / package).rglob("*.py"):
        if path.stem.endswith("_node"):
            continue
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            names = []
            if isinstance(node, ast.Import):
                names = [alias.name.split(".")[0] for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module.split(".")[0]]
            if ROS_CLIENT & set(names):
                offenders.append(str(path.relative_to(SRC)))
    assert not offenders, f"rclpy imported outside the *_node modules: {sorted(set(offenders))}"
