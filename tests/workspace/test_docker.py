"""docker/: the image installs what ``make setup`` installs and runs ``dlgp`` headless; compose starts
``dlgp run`` on files that exist. (No Docker engine here: the files are read, not built.)"""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[2]


def test_the_dockerfile_sets_up_as_make_does_and_runs_dlgp_headless() -> None:
    text = (ROOT / "docker" / "Dockerfile").read_text()
    assert "RUN make setup" in text and "COPY . /dlgp" in text
    for setting in (
        "ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST",
        "RMW_IMPLEMENTATION=rmw_fastrtps_cpp",
        "MUJOCO_GL=egl",
    ):
        assert setting in text
    assert 'ENTRYPOINT ["dlgp"]' in text
    python = re.search(r"^FROM python:(\d+\.\d+)", text, re.MULTILINE)
    assert python is not None
    target = re.search(r'target-version = "py(\d)(\d+)"', (ROOT / "pyproject.toml").read_text())
    assert target is not None and python.group(1) == f"{target.group(1)}.{target.group(2)}"


def test_compose_runs_dlgp_on_files_of_the_repository() -> None:
    compose = yaml.safe_load((ROOT / "docker" / "compose.yaml").read_text())
    service = compose["services"]["dlgp"]
    assert service["build"]["dockerfile"] == "docker/Dockerfile"
    assert service["environment"]["MUJOCO_GL"] == "egl"
    words = shlex.split(" ".join(service["command"]))
    assert "dlgp" in words and words[words.index("dlgp") + 1] == "run"
    for word in words:
        if word.startswith("ros2_ws/"):
            assert (ROOT / word).is_file(), word
