"""The control node must run on a real Franka: importing it must not load the simulator (MuJoCo)."""

from __future__ import annotations

import subprocess
import sys


def test_control_node_does_not_import_mujoco() -> None:
    code = "import sys, dlgp_control.control_node; print('mujoco' in sys.modules)"
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True
    )
    assert out.stdout.strip() == "False"
