"""Shared fixtures of the planner tests."""

from __future__ import annotations

import copy
from importlib import resources
from pathlib import Path
from typing import Any

import pytest
from dlgp_planner.documents import read_json


@pytest.fixture
def fig3_path() -> Path:
    return Path(str(resources.files("dlgp_planner").joinpath("problems", "fig3.json")))


@pytest.fixture
def fig3_doc(fig3_path: Path) -> dict[str, Any]:
    doc: dict[str, Any] = read_json(fig3_path)
    return copy.deepcopy(doc)
