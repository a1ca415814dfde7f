"""The workspace is a real colcon workspace: every package builds, every declared executable is
installed where ``ros2 run PKG EXE`` looks for it (``install/PKG/lib/PKG/EXE``) and every node's
parameter file where launch files look for it (``install/PKG/share/PKG/config/NODE.yaml``), and the
launch file where ``ros2 launch dlgp_bringup dlgp.launch.py`` looks for it."""

from __future__ import annotations

import ast
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SRC = ROOT / "ros2_ws" / "src"
#: The parameter file of each node, by package.
NODE_CONFIGS = {
    "dlgp_sim": ["sim_node.yaml"],
    "dlgp_perception": ["perception_node.yaml"],
    "dlgp_control": ["control_node.yaml"],
    "dlgp_planner": ["planner_node.yaml"],
}


def _console_scripts(setup_py: Path) -> list[str]:
    tree = ast.parse(setup_py.read_text())
    names: list[str] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Dict):
            for key, value in zip(node.keys, node.values, strict=True):
                if isinstance(key, ast.Constant) and key.value == "console_scripts":
                    assert isinstance(value, ast.List)
                    for elt in value.elts:
                        assert isinstance(elt, ast.Constant)
                        names.append(str(elt.value).split("=")[0].strip())
    return names


def test_colcon_build_installs_every_executable(tmp_path: Path) -> None:
    colcon = Path(sys.executable).parent / "colcon"
    result = subprocess.run(
        [
            str(colcon),
            "--log-base",
            str(tmp_path / "log"),
            "build",
            "--base-paths",
            str(SRC),
            "--build-base",
            str(tmp_path / "build"),
            "--install-base",
            str(tmp_path / "install"),
        ],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=tmp_path,
    )
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    packages = sorted(p.name for p in SRC.iterdir() if (p / "package.xml").exists())
    assert packages == [
        "dlgp_bench",
        "dlgp_bringup",
        "dlgp_control",
        "dlgp_description",
        "dlgp_interfaces",
        "dlgp_perception",
        "dlgp_planner",
        "dlgp_sim",
    ]
    for pkg in packages:
        install = tmp_path / "install" / pkg
        assert (install / "share" / "ament_index" / "resource_index" / "packages" / pkg).exists()
        assert (install / "share" / pkg / "package.xml").exists()
        for exe in _console_scripts(SRC / pkg / "setup.py"):
            path = install / "lib" / pkg / exe
            assert path.exists(), f"{pkg}/{exe} not installed at {path}"
            assert os.access(path, os.X_OK)
        sources = sorted(p.name for p in (SRC / pkg / "config").glob("*.yaml"))
        assert sources == NODE_CONFIGS.get(pkg, []), f"{pkg}: config/ holds {sources}"
        for name in sources:
            installed = install / "share" / pkg / "config" / name
            assert installed.is_file(), f"{pkg}/config/{name} not installed at {installed}"
            assert installed.read_bytes() == (SRC / pkg / "config" / name).read_bytes()
    launch_file = (
        tmp_path / "install" / "dlgp_bringup" / "share" / "dlgp_bringup" / "launch" / "dlgp.launch.py"
    )
    assert launch_file.is_file(), f"the launch file is not installed at {launch_file}"
    # an installed executable runs from the install space
    site = next((tmp_path / "install" / "dlgp_planner" / "lib").glob("python3*/site-packages"))
    env = dict(os.environ, PYTHONPATH=f"{site}{os.pathsep}{os.environ.get('PYTHONPATH', '')}")
    run = subprocess.run(
        [str(tmp_path / "install" / "dlgp_planner" / "lib" / "dlgp_planner" / "dlgp-plan"), "--help"],
        capture_output=True,
        text=True,
        env=env,
        timeout=60,
    )
    assert run.returncode == 0 and "dlgp-plan" in run.stdout
