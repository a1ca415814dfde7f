"""planner_node's parameters: its YAML file holds the defaults and is accepted, bad values stop it at once."""

from __future__ import annotations

from pathlib import Path

import pytest
from dlgp_bringup.node_process import NodeProcess
from dlgp_interfaces.ros.parameters import EXIT_BAD_PARAMETER
from dlgp_planner.planner_node import PARAMETERS
from support.node_runs import (
    config_file,
    run_to_exit,
    startup_domain,
    wait_for_output,
    write_parameters,
    yaml_parameters,
)

NODE, MODULE = "planner_node", "dlgp_planner.planner_node"
CONFIG = config_file("dlgp_planner", NODE)


def test_the_yaml_file_holds_every_default() -> None:
    values = yaml_parameters(CONFIG, NODE)
    defaults = {s.name: s.default for s in PARAMETERS if not s.optional}
    assert values == defaults
    assert {k: type(v) for k, v in values.items()} == {k: type(v) for k, v in defaults.items()}
    assert not [s for s in PARAMETERS if s.optional]


def test_started_with_its_yaml_file_the_files_values_take_effect(tmp_path: Path) -> None:
    values = yaml_parameters(CONFIG, NODE)
    values.update(rate=5.0, dts_timeout=0.5, rules="spec", full_opt=True)
    path = write_parameters(tmp_path / "planner_node.yaml", NODE, values)
    node = NodeProcess(MODULE, startup_domain(), tmp_path / "planner.log", ["--params-file", str(path)])
    try:
        assert wait_for_output(
            node, "planning at 5 Hz, DTS (spec rules) up to 0.5 s, full optimisation on"
        ), node.output()
    finally:
        assert node.stop() == 0, node.output()


@pytest.mark.parametrize(
    ("args", "says"),
    [
        (["-p", "rate:=0.0"], "rate: 0.0 is out of range, must be in [0.1, 1000]"),
        (["-p", "position_tolerance:=.nan"], "position_tolerance: nan is out of range, must be in [0, 1]"),
        (["-p", "landing_tolerance:=-0.05"], "landing_tolerance: -0.05 is out of range, must be in [0, 1]"),
        (
            ["-p", "landing_yaw_tolerance_deg:=90.0"],
            "landing_yaw_tolerance_deg: 90.0 is out of range, must be in [0, 45]",
        ),
        (["-p", "rules:=paper"], "rules: 'paper' is not one of panda, spec"),
        (["-p", "problem:=no-such-problem"], "problem: "),
    ],
)
def test_a_bad_parameter_stops_the_node_naming_it(args: list[str], says: str) -> None:
    run = run_to_exit(MODULE, args)
    assert run.returncode == EXIT_BAD_PARAMETER, run.stderr
    assert "[FATAL]" in run.stderr and f"[{NODE}]: not started: parameter {says}" in run.stderr, run.stderr
    assert "Traceback" not in run.stderr
