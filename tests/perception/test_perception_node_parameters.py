"""perception_node's parameters: its YAML file holds the defaults and is accepted, bad values stop it at once."""

from __future__ import annotations

from pathlib import Path

import pytest
from dlgp_bringup.node_process import NodeProcess
from dlgp_interfaces.ros.parameters import EXIT_BAD_PARAMETER
from dlgp_perception.perception_node import PARAMETERS
from support.node_runs import (
    config_file,
    run_to_exit,
    startup_domain,
    wait_for_output,
    write_parameters,
    yaml_parameters,
)

NODE, MODULE = "perception_node", "dlgp_perception.perception_node"
CONFIG = config_file("dlgp_perception", NODE)


def test_the_yaml_file_holds_every_default_and_names_every_optional_parameter() -> None:
    values = yaml_parameters(CONFIG, NODE)
    defaults = {s.name: s.default for s in PARAMETERS if not s.optional}
    assert values == defaults
    assert {k: type(v) for k, v in values.items()} == {k: type(v) for k, v in defaults.items()}
    text = CONFIG.read_text()
    for spec in PARAMETERS:
        if spec.optional:
            assert f"# {spec.name}: " in text, f"{spec.name}: not shown (commented out) in {CONFIG}"


def test_started_with_its_yaml_file_the_files_values_take_effect(tmp_path: Path) -> None:
    values = yaml_parameters(CONFIG, NODE)
    values["camera_position"] = [0.45, 0.05, 1.1]  # an optional parameter, given in the file
    path = write_parameters(tmp_path / "perception_node.yaml", NODE, values)
    node = NodeProcess(MODULE, startup_domain(), tmp_path / "perception.log", ["--params-file", str(path)])
    try:
        assert wait_for_output(node, "camera at (0.450, 0.050, 1.100) m"), node.output()
    finally:
        assert node.stop() == 0, node.output()


@pytest.mark.parametrize(
    ("args", "says"),
    [
        (
            ["-p", "camera_pose:=[0.5, 0.0, 1.2, 1.0, 0.0, 0.0]"],
            "camera_pose: [0.5, 0.0, 1.2, 1.0, 0.0, 0.0] has 6 numbers, needs 7",
        ),
        (
            ["-p", "camera_pose:=[0.5, 0.0, 1.2, 0.0, 0.0, 0.0, 0.0]"],
            "camera_pose: camera quaternion has zero norm",
        ),
        (
            [
                "-p",
                "camera_pose:=[0.5, 0.0, 1.2, 1.0, 0.0, 0.0, 0.0]",
                "-p",
                "camera_lookat:=[0.5, 0.0, 0.0]",
            ],
            "camera_pose: give either camera_pose or camera_position/camera_lookat, not both",
        ),
        (
            ["-p", "extrinsics:=board", "-p", "camera_pose:=[0.5, 0.0, 1.2, 1.0, 0.0, 0.0, 0.0]"],
            "camera_pose: extrinsics:=board measures the camera pose",
        ),
        (["-p", "extrinsics:=sky"], "extrinsics: 'sky' is not one of problem, board"),
        (["-p", "jump_angle_deg:=400.0"], "jump_angle_deg: 400.0 is out of range, must be in [0, 180]"),
        (["-p", "board_frames:=0"], "board_frames: 0 is out of range, must be in [1, 1000]"),
    ],
)
def test_a_bad_parameter_stops_the_node_naming_it(args: list[str], says: str) -> None:
    run = run_to_exit(MODULE, args)
    assert run.returncode == EXIT_BAD_PARAMETER, run.stderr
    assert "[FATAL]" in run.stderr and f"[{NODE}]: not started: parameter {says}" in run.stderr, run.stderr
    assert "Traceback" not in run.stderr
