"""sim_node's parameters: its YAML file holds the defaults and is accepted, bad values stop it at once."""

from __future__ import annotations

from pathlib import Path

import pytest
from dlgp_bringup.node_process import NodeProcess
from dlgp_interfaces.ros.parameters import EXIT_BAD_PARAMETER
from dlgp_sim.sim_node import PARAMETERS
from support.node_runs import (
    config_file,
    run_to_exit,
    startup_domain,
    wait_for_output,
    write_parameters,
    yaml_parameters,
)

NODE, MODULE = "sim_node", "dlgp_sim.sim_node"
CONFIG = config_file("dlgp_sim", NODE)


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
    values.update(physics_rate=500.0, camera_width=320, stats_period=0.5)
    path = write_parameters(tmp_path / "sim_node.yaml", NODE, values)
    node = NodeProcess(MODULE, startup_domain(), tmp_path / "sim.log", ["--params-file", str(path)])
    try:
        assert wait_for_output(node, "physics 500 Hz"), node.output()
        assert "camera 320x480" in node.output()  # an optional parameter, given in the file
        # stats every 0.5 s of wall time, not the default 10 s: three lines within 6 s
        assert wait_for_output(node, "stats: rtf", timeout=6.0, count=3), node.output()
    finally:
        assert node.stop() == 0, node.output()


@pytest.mark.parametrize(
    ("args", "says"),
    [
        (["-p", "physics_rate:=100000.0"], "physics_rate: 100000.0 is out of range, must be in [50, 20000]"),
        (["-p", "physics_rate:=1000"], "physics_rate: 1000 is of type INTEGER, must be a floating-point"),
        (["-p", "camera_position:=[0.5, 0.0]"], "camera_position: [0.5, 0.0] has 2 numbers, needs 3"),
        (["-p", "camera_lookat:=[0.5, .nan, 0.0]"], "camera_lookat: [0.5, nan, 0.0] is not finite"),
        (["-p", "camera_fovy:=200.0"], "camera_fovy: 200.0 is out of range, must be in [1, 170]"),
        (["-p", "clock_every:=0"], "clock_every: 0 is out of range, must be >= 1"),
        (
            ["-p", "camera_position:=[0.5, 0.0, 1.0]", "-p", "camera_lookat:=[0.5, 0.0, 1.0]"],
            "camera_position, camera_lookat: camera lookat must differ from its position",
        ),
        (["-p", "problem:=no_such_problem"], "problem: problem 'no_such_problem' is neither a file"),
    ],
)
def test_a_bad_parameter_stops_the_node_naming_it(args: list[str], says: str) -> None:
    run = run_to_exit(MODULE, args)
    assert run.returncode == EXIT_BAD_PARAMETER, run.stderr
    assert "[FATAL]" in run.stderr and f"[{NODE}]: not started: parameter {says}" in run.stderr, run.stderr
    assert "Traceback" not in run.stderr


def test_a_bad_value_in_the_yaml_file_stops_the_node_naming_it(tmp_path: Path) -> None:
    values = yaml_parameters(CONFIG, NODE)
    values["real_time_factor"] = -1.0
    path = write_parameters(tmp_path / "bad.yaml", NODE, values)
    run = run_to_exit(MODULE, ["--params-file", str(path)])
    assert run.returncode == EXIT_BAD_PARAMETER, run.stderr
    assert "parameter real_time_factor: -1.0 is out of range, must be >= 0" in run.stderr, run.stderr
