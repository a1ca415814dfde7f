"""Problem files (``dlgp-problem/1``, docs/spec/problem-and-plan.md): typed model, loading and checks.

Lengths in metres, angles in radians, world frame = robot base frame (x forward, y left, z up), table
surface at z = 0. The problem file is the one scene description of the whole stack: the simulator, the
perception and the planner all read it through :func:`load_problem`.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Literal

from dlgp_interfaces.documents import DocumentError, check_schema, read_json, write_json_atomic

PROBLEM_FORMAT = "dlgp-problem/1"
DEFAULT_MARKER_DICT = "DICT_4X4_50"
Family = Literal["op", "tower", "tower_tool"]


@dataclass(frozen=True)
class BlockSpec:
    """A box block: square footprint of side ``size`` (m), ``height`` (m), ArUco ``marker_id`` on top.

    Exactly one of ``pose`` (x, y, yaw of its centre on the table) and ``on`` (name of the block it sits
    centred on) is set.
    """

    name: str
    marker_id: int
    size: float
    height: float
    pose: tuple[float, float, float] | None = None
    on: str | None = None


@dataclass(frozen=True)
class ToolSpec:
    """The L-shaped hook: ``hook_reach`` (m) beyond ``r_max``, resting in ``holder`` (x, y, yaw)."""

    name: str
    hook_reach: float
    holder: tuple[float, float, float]


@dataclass(frozen=True)
class TowerGoal:
    """Stack ``order`` (bottom -> top) with ``order[0]`` centred at ``base`` (x, y), hand empty."""

    base: tuple[float, float]
    order: tuple[str, ...]


@dataclass(frozen=True)
class HoldingGoal:
    """The hand holds ``block`` after the last action."""

    block: str


Goal = TowerGoal | HoldingGoal


@dataclass(frozen=True)
class Problem:
    """A tabletop TAMP problem: scene, reach of the arm and goal."""

    name: str
    family: Family
    workspace_x: tuple[float, float]
    workspace_y: tuple[float, float]
    r_min: float
    r_max: float
    clearance: float
    ee_home: tuple[float, float]
    blocks: tuple[BlockSpec, ...]
    goal: Goal
    tool: ToolSpec | None = None
    marker_dict: str = DEFAULT_MARKER_DICT
    extra: dict[str, Any] = field(default_factory=dict, compare=False)

    @property
    def size(self) -> float:
        """Common side length (m) of every block's square footprint."""
        return self.blocks[0].size

    def block(self, name: str) -> BlockSpec:
        """The block called ``name`` (KeyError if there is none)."""
        for spec in self.blocks:
            if spec.name == name:
                return spec
        raise KeyError(name)

    @property
    def block_names(self) -> tuple[str, ...]:
        return tuple(spec.name for spec in self.blocks)

    def to_dict(self) -> dict[str, Any]:
        """The problem as a ``dlgp-problem/1`` document (fields this model does not know are kept)."""
        doc: dict[str, Any] = dict(self.extra)
        doc.update(
            {
                "format": PROBLEM_FORMAT,
                "name": self.name,
                "family": self.family,
                "workspace": {"x": list(self.workspace_x), "y": list(self.workspace_y)},
                "reach": {"r_min": self.r_min, "r_max": self.r_max},
                "clearance": self.clearance,
                "ee_home": list(self.ee_home),
            }
        )
        if self.marker_dict != DEFAULT_MARKER_DICT:
            doc["marker_dict"] = self.marker_dict
        blocks = []
        for spec in self.blocks:
            entry: dict[str, Any] = {
                "name": spec.name,
                "marker_id": spec.marker_id,
                "size": spec.size,
                "height": spec.height,
            }
            if spec.pose is not None:
                entry["pose"] = list(spec.pose)
            else:
                entry["on"] = spec.on
            blocks.append(entry)
        doc["blocks"] = blocks
        if self.tool is not None:
            doc["tool"] = {
                "name": self.tool.name,
                "hook_reach": self.tool.hook_reach,
                "holder": list(self.tool.holder),
            }
        if isinstance(self.goal, TowerGoal):
            doc["goal"] = {"tower": {"base": list(self.goal.base), "order": list(self.goal.order)}}
        else:
            doc["goal"] = {"holding": self.goal.block}
        return doc


_KNOWN_KEYS = {
    "format",
    "name",
    "family",
    "workspace",
    "reach",
    "clearance",
    "ee_home",
    "marker_dict",
    "blocks",
    "tool",
    "goal",
}


def _finite(values: list[float], where: str, source: str | None) -> None:
    for value in values:
        if not math.isfinite(value):
            raise DocumentError(where, f"must be finite, got {value}", source)


def parse_problem(doc: Any, source: str | None = None) -> Problem:
    """Check a decoded ``dlgp-problem/1`` document against its schema and the spec's rules."""
    check_schema(doc, "problem", source)
    ws = doc["workspace"]
    for axis in ("x", "y"):
        lo, hi = ws[axis]
        _finite([lo, hi], f"workspace.{axis}", source)
        if not lo < hi:
            raise DocumentError(
                f"workspace.{axis}", f"lower bound {lo} must be below upper bound {hi}", source
            )
    r_min, r_max = doc["reach"]["r_min"], doc["reach"]["r_max"]
    if not r_min < r_max:
        raise DocumentError("reach", f"r_min {r_min} must be below r_max {r_max}", source)
    _finite(list(doc["ee_home"]), "ee_home", source)

    blocks: list[BlockSpec] = []
    names: set[str] = set()
    ids: set[int] = set()
    size0 = doc["blocks"][0]["size"]
    for i, entry in enumerate(doc["blocks"]):
        where = f"blocks[{i}]"
        name = entry["name"]
        if name in names:
            raise DocumentError(f"{where}.name", f"duplicate block name {name!r}", source)
        if name in ("table", "holder"):
            raise DocumentError(f"{where}.name", f"{name!r} is reserved for targets", source)
        if entry["marker_id"] in ids:
            raise DocumentError(f"{where}.marker_id", f"duplicate marker id {entry['marker_id']}", source)
        if abs(entry["size"] - size0) > 1e-12:
            raise DocumentError(
                f"{where}.size", f"all blocks must have the same size ({size0}), got {entry['size']}", source
            )
        pose = None
        if "pose" in entry:
            _finite(list(entry["pose"]), f"{where}.pose", source)
            pose = (float(entry["pose"][0]), float(entry["pose"][1]), float(entry["pose"][2]))
        names.add(name)
        ids.add(entry["marker_id"])
        blocks.append(
            BlockSpec(
                name=name,
                marker_id=int(entry["marker_id"]),
                size=float(entry["size"]),
                height=float(entry["height"]),
                pose=pose,
                on=entry.get("on"),
            )
        )
    supported: set[str] = set()
    for i, spec in enumerate(blocks):
        if spec.on is None:
            continue
        if spec.on not in names:
            raise DocumentError(f"blocks[{i}].on", f"unknown block {spec.on!r}", source)
        if spec.on == spec.name:
            raise DocumentError(f"blocks[{i}].on", "a block cannot sit on itself", source)
        if spec.on in supported:
            raise DocumentError(f"blocks[{i}].on", f"block {spec.on!r} already carries another block", source)
        supported.add(spec.on)
    by_name = {spec.name: spec for spec in blocks}
    for i, spec in enumerate(blocks):
        seen = {spec.name}
        below = spec.on
        while below is not None:
            if below in seen:
                raise DocumentError(f"blocks[{i}].on", "blocks stacked in a cycle", source)
            seen.add(below)
            below = by_name[below].on

    tool = None
    if "tool" in doc:
        t = doc["tool"]
        _finite(list(t["holder"]), "tool.holder", source)
        if t["name"] in names:
            raise DocumentError("tool.name", f"tool name {t['name']!r} is also a block name", source)
        tool = ToolSpec(t["name"], float(t["hook_reach"]), (t["holder"][0], t["holder"][1], t["holder"][2]))
    family = doc["family"]
    if family == "tower_tool" and tool is None:
        raise DocumentError("tool", "family tower_tool needs a tool", source)

    goal: Goal
    if "tower" in doc["goal"]:
        tower = doc["goal"]["tower"]
        order = tuple(tower["order"])
        for j, name in enumerate(order):
            if name not in names:
                raise DocumentError(f"goal.tower.order[{j}]", f"unknown block {name!r}", source)
        if len(set(order)) != len(order):
            raise DocumentError("goal.tower.order", "a block appears twice", source)
        _finite(list(tower["base"]), "goal.tower.base", source)
        goal = TowerGoal((float(tower["base"][0]), float(tower["base"][1])), order)
    else:
        if doc["goal"]["holding"] not in names:
            raise DocumentError("goal.holding", f"unknown block {doc['goal']['holding']!r}", source)
        goal = HoldingGoal(doc["goal"]["holding"])
    if family == "op" and not isinstance(goal, HoldingGoal):
        raise DocumentError("goal", "family op needs a holding goal", source)
    if family in ("tower", "tower_tool") and not isinstance(goal, TowerGoal):
        raise DocumentError("goal", f"family {family} needs a tower goal", source)

    return Problem(
        name=doc["name"],
        family=family,
        workspace_x=(float(ws["x"][0]), float(ws["x"][1])),
        workspace_y=(float(ws["y"][0]), float(ws["y"][1])),
        r_min=float(r_min),
        r_max=float(r_max),
        clearance=float(doc["clearance"]),
        ee_home=(float(doc["ee_home"][0]), float(doc["ee_home"][1])),
        blocks=tuple(blocks),
        goal=goal,
        tool=tool,
        marker_dict=doc.get("marker_dict", DEFAULT_MARKER_DICT),
        extra={k: v for k, v in doc.items() if k not in _KNOWN_KEYS},
    )


def initial_block_pose(problem: Problem, name: str) -> tuple[tuple[float, float, float], float]:
    """Initial centre (x, y, z) (m) and yaw (rad) of block ``name`` as the problem file places it: on the
    table, or centred on the block below it with that block's yaw (down to the table)."""
    chain = [problem.block(name)]
    while chain[-1].on is not None:
        chain.append(problem.block(chain[-1].on))
    base = chain[-1]
    assert base.pose is not None  # parse_problem guarantees every column ends on the table
    below = sum(b.height for b in chain[1:])
    return (base.pose[0], base.pose[1], below + chain[0].height / 2.0), base.pose[2]


def load_problem(path: str | os.PathLike[str]) -> Problem:
    """Read and check a problem file; a bad file raises :class:`DocumentError` naming field and reason."""
    return parse_problem(read_json(path), source=str(path))


def save_problem(problem: Problem, path: str | os.PathLike[str]) -> None:
    """Write ``problem`` atomically as a ``dlgp-problem/1`` file."""
    write_json_atomic(path, problem.to_dict())


def packaged_problem_names() -> list[str]:
    """Names of the problems shipped in ``dlgp_interfaces/problems`` (e.g. ``fig3``)."""
    folder = resources.files("dlgp_interfaces").joinpath("problems")
    return sorted(
        entry.name.removesuffix(".json") for entry in folder.iterdir() if entry.name.endswith(".json")
    )


def resolve_problem(value: str) -> Problem:
    """The ``problem`` parameter of every node: a path to a problem file or a packaged problem's name.

    A value naming an existing file is read as a path. FileNotFoundError lists the packaged names if
    nothing matches; a bad file raises :class:`DocumentError`.
    """
    if not value:
        raise FileNotFoundError("no problem given (parameter 'problem' is empty)")
    path = Path(value)
    if path.is_file():
        return load_problem(path)
    name = value.removesuffix(".json")
    packaged = resources.files("dlgp_interfaces").joinpath("problems", f"{name}.json")
    if packaged.is_file():
        with resources.as_file(packaged) as file:
            return load_problem(file)
    raise FileNotFoundError(
        f"problem {value!r} is neither a file nor a packaged problem {packaged_problem_names()}"
    )
