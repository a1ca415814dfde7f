"""``dlgp_bringup/launch/dlgp.launch.py`` parses and describes the four nodes of ``dlgp run``.

There is no ``ros2 launch`` (nor ``launch`` / ``launch_ros``) in a pip-installed ROS 2, so where they
are missing the file is loaded against small stand-ins of the few classes it uses, which record their
arguments; with a real ``launch`` installed, the real classes are used and only the import is checked.
"""

from __future__ import annotations

import importlib.util
import sys
import types
from pathlib import Path
from typing import Any

import pytest

LAUNCH_FILE = Path(__file__).resolve().parents[2] / "ros2_ws/src/dlgp_bringup/launch/dlgp.launch.py"


class _Recorded:
    def __init__(self, *args: Any, **kwargs: Any) -> None:
        self.args, self.kwargs = args, kwargs


def _stub_modules(share: Path) -> dict[str, types.ModuleType]:
    modules: dict[str, types.ModuleType] = {}

    def module(name: str, **attrs: Any) -> None:
        mod = types.ModuleType(name)
        for key, value in attrs.items():
            setattr(mod, key, value)
        modules[name] = mod

    class LaunchDescription(_Recorded):
        pass

    class Node(_Recorded):
        pass

    class DeclareLaunchArgument(_Recorded):
        pass

    class LaunchConfiguration(_Recorded):
        pass

    class IfCondition(_Recorded):
        pass

    class UnlessCondition(_Recorded):
        pass

    module("launch", LaunchDescription=LaunchDescription)
    module("launch.actions", DeclareLaunchArgument=DeclareLaunchArgument)
    module("launch.conditions", IfCondition=IfCondition, UnlessCondition=UnlessCondition)
    module("launch.substitutions", LaunchConfiguration=LaunchConfiguration)
    module("launch_ros")
    module("launch_ros.actions", Node=Node)
    module("ament_index_python")
    module("ament_index_python.packages", get_package_share_directory=lambda pkg: str(share / pkg))
    return modules


def _load() -> types.ModuleType:
    spec = importlib.util.spec_from_file_location("dlgp_launch", LAUNCH_FILE)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_launch_file_starts_the_four_nodes_with_their_parameter_files(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    if importlib.util.find_spec("launch") is not None:  # a full ROS 2 install: the real thing
        assert _load().generate_launch_description() is not None
        return
    for name, stub in _stub_modules(tmp_path / "share").items():
        monkeypatch.setitem(sys.modules, name, stub)
    description = _load().generate_launch_description()
    (entities,) = description.args
    arguments = {
        e.args[0]: e.kwargs.get("default_value")
        for e in entities
        if type(e).__name__ == "DeclareLaunchArgument"
    }
    assert arguments["problem"] == "fig3" and arguments["lockstep_timeout"] == "0.5"
    sim = next(e for e in entities if type(e).__name__ == "Node" and e.kwargs["package"] == "dlgp_sim")
    assert any(isinstance(p, dict) and p.get("arm_start") == "ready" for p in sim.kwargs["parameters"])
    nodes = [e for e in entities if type(e).__name__ == "Node"]
    started = {
        (
            n.kwargs["package"],
            n.kwargs["executable"] if isinstance(n.kwargs["executable"], str) else "planner",
        )
        for n in nodes
    }
    assert started == {
        ("dlgp_sim", "sim_node"),
        ("dlgp_perception", "perception_node"),
        ("dlgp_control", "control_node"),
        ("dlgp_planner", "planner"),
    }
    for node in nodes:
        parameters = node.kwargs["parameters"]
        if node.kwargs["package"] != "dlgp_planner":
            package, executable = node.kwargs["package"], node.kwargs["executable"]
            assert parameters[0] == str(tmp_path / "share" / package / "config" / f"{executable}.yaml")
        assert any(isinstance(p, dict) and p.get("use_sim_time") is True for p in parameters)
        # the ground-truth variants remap block poses, the perception variants do not
        condition = type(node.kwargs.get("condition")).__name__
        remapped = ("/dlgp/block_poses", "/sim/ground_truth") in node.kwargs.get("remappings", [])
        assert remapped == (condition == "IfCondition")
