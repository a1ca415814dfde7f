"""control_node's parameters: its YAML file holds the defaults and is accepted, bad values stop it at once."""

from __future__ import annotations

from pathlib import Path

import pytest
from dlgp_bringup.node_process import NodeProcess
from dlgp_control.control_node import PARAMETERS
from dlgp_interfaces.ros.parameters import EXIT_BAD_PARAMETER
from support.node_runs import (
    config_file,
    run_to_exit,
    startup_domain,
    wait_for_output,
    write_parameters,
    yaml_parameters,
)

NODE, MODULE = "control_node", "dlgp_control.control_node"
CONFIG = config_file("dlgp_control", NODE)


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
    values.update(position_frequency=15.0, max_linear_speed=0.25, stats_path=str(tmp_path / "stats.json"))
    path = write_parameters(tmp_path / "control_node.yaml", NODE, values)
    node = NodeProcess(MODULE, startup_domain(), tmp_path / "control.log", ["--params-file", str(path)])
    try:
        assert wait_for_output(node, "OSC at 15 rad/s, v_max 0.25 m/s"), node.output()
    finally:
        assert node.stop() == 0, node.output()
    assert (tmp_path / "stats.json").is_file()  # the optional stats_path, given in the file


@pytest.mark.parametrize(
    ("args", "says"),
    [
        (["-p", "status_rate:=0.0"], "status_rate: 0.0 is out of range, must be in [0.1, 10000]"),
        (["-p", "max_linear_speed:=.inf"], "max_linear_speed: inf is not finite"),
        (["-p", "position_frequency:=-20.0"], "position_frequency: -20.0 is out of range, must be >= 0"),
        (["-p", "stats_path:=''"], "stats_path: empty: leave it unset instead"),
    ],
)
def test_a_bad_parameter_stops_the_node_naming_it(args: list[str], says: str) -> None:
    run = run_to_exit(MODULE, args)
    assert run.returncode == EXIT_BAD_PARAMETER, run.stderr
    assert "[FATAL]" in run.stderr and f"[{NODE}]: not started: parameter {says}" in run.stderr, run.stderr
    assert "Traceback" not in run.stderr
