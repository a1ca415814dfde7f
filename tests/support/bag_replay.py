"""Recorded closed-loop runs replayed into ``planner_node``, in lock-step with its 10 Hz cycle.

A fixture (``tests/support/data/bags/NAME/``, cut by ``dlgp-bag-fixture``) holds the run's problem file
and a bag of what the planner read (``/clock``, ``/dlgp/block_poses``, ``/dlgp/action_status``) and
what it wrote (``/dlgp/plan``, ``/dlgp/action``). :class:`LockstepReplay` publishes the inputs into a
real planner node at their recorded sim times and collects the node's plans and actions:

- **when**: the clock at the recorded cycles' own stamps (:meth:`LockstepReplay.clock_ns`) and the
  recorded clocks between them; every other input at the later of its bag time and its own stamp (a
  status's ``stamp``; a MarkerArray's newest marker + :data:`POSE_DELAY_NS`). The launcher stores a
  status or poses at its last ground-truth time (30 Hz), which can be before the message was made;
  nothing is delivered before it was made. An input due at a clock's time goes after it: the
  controller answers a cycle's action at that cycle's time, after the cycle (a status naming the plan
  made in a cycle cannot come before it).
- **lock-step**: before each clock that starts a new cycle (crosses a multiple of ``1 / rate``), the
  replay lets the inputs already published settle (``settle`` s of wall time), publishes the clock,
  and waits (up to ``cycle_timeout`` s, 60 by default, the clock published again each second) for
  the plan that cycle publishes (20 s was too short once, with 15 closed-loop episodes sharing the
  two cores: a cap on a wait, not a timed assertion). So each cycle sees the inputs due before its
  stamp and none due later (the settle is a margin: the inputs were sent to the node's process
  before the clock, and the node's timer fires only after its clock callback).
- **plan ids**: the recorded statuses name the recorded plans (``p-XXXXXX-N``, a random prefix per
  node start); their prefix is rewritten to the replayed node's, so the N-th plan the controller
  reported on is the N-th plan of the replay.

What each cycle saw is kept (:attr:`LockstepReplay.seen_poses`, :attr:`LockstepReplay.seen_status`)
so that a test can rebuild the perceived state a plan was made from.
"""

from __future__ import annotations

import json
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from builtin_interfaces.msg import Time
from dlgp_bringup.bag import BagMessage, read_bag
from dlgp_bringup.ros_graph import RosGraph
from dlgp_interfaces.block_poses import BlockPose, from_marker_array
from dlgp_interfaces.plan import parse_plan
from dlgp_interfaces.problem import Problem, resolve_problem
from dlgp_planner.perceived_state import perceive_state, poses_of_state
from dlgp_planner.state import WorldState
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String
from visualization_msgs.msg import MarkerArray

BAGS = Path(__file__).resolve().parent / "data" / "bags"
INPUTS = ("/clock", "/dlgp/block_poses", "/dlgp/action_status")
OUTPUTS = ("/dlgp/plan", "/dlgp/action")
NS_PER_S = 1_000_000_000


@dataclass(frozen=True)
class Fixture:
    """A recorded run: its folder, problem, the inputs in bag order, the recorded plans and actions
    (documents, in bag order)."""

    folder: Path
    problem: Problem
    inputs: list[BagMessage]
    plans: list[dict[str, Any]]
    actions: list[dict[str, Any]]

    @property
    def name(self) -> str:
        return self.folder.name

    @property
    def end(self) -> float:
        """Sim time of the last recorded clock (s)."""
        return max(m.t_ns for m in self.inputs if m.topic == "/clock") / NS_PER_S


def fixture_names() -> list[str]:
    """The fixtures under :data:`BAGS`."""
    return sorted(p.parent.name for p in BAGS.glob("*/fixture.json"))


def load_fixture(name: str) -> Fixture:
    folder = BAGS / name
    bag = folder / "bag"
    inputs = list(read_bag(bag, INPUTS))
    outputs = list(read_bag(bag, OUTPUTS))
    docs = [(m.topic, json.loads(m.msg.data)) for m in outputs]
    return Fixture(
        folder,
        resolve_problem(str(folder / "problem.json")),
        inputs,
        [d for t, d in docs if t == "/dlgp/plan"],
        [d for t, d in docs if t == "/dlgp/action"],
    )


#: Sim time (ns) between a camera frame and its poses reaching the planner, in the replay: one control
#: step. The bag does not hold the real delay (the launcher stores poses at its last ground-truth time,
#: which lags the frames); a frame taken at a cycle's very instant reaches the next cycle.
POSE_DELAY_NS = 1_000_000


def delivery_ns(item: BagMessage) -> int:
    """When the replay publishes ``item`` (ns of sim time): the later of its bag time and its stamp (a
    status's ``stamp``; a MarkerArray's newest marker + :data:`POSE_DELAY_NS`)."""
    if item.topic == "/clock":
        return item.t_ns
    if item.topic == "/dlgp/action_status":
        own = round(float(json.loads(item.msg.data)["stamp"]) * NS_PER_S)
    else:
        stamps = [m.header.stamp for m in item.msg.markers]
        own = max((s.sec * NS_PER_S + s.nanosec for s in stamps), default=0) + POSE_DELAY_NS
    return max(item.t_ns, own)


def plan_id_prefix(plan_id: str) -> str:
    """``p-09fd4d`` of ``p-09fd4d-12``."""
    return plan_id.rsplit("-", 1)[0]


def skeleton(action: dict[str, Any]) -> tuple[str, str, str | None]:
    """(kind, object, kind of target: table, holder, block or None) of a ``dlgp-action/1`` action."""
    to = action.get("to")
    target = None if to is None else to["on"] if to["on"] in ("table", "holder") else "block"
    return action["kind"], action["object"], target


def collapsed(items: list[Any]) -> list[Any]:
    """``items`` with consecutive duplicates dropped."""
    return [x for i, x in enumerate(items) if i == 0 or x != items[i - 1]]


class LockstepReplay:
    """Replays a fixture's inputs into the planner node on ``graph``'s domain; see the module docstring.

    After :meth:`run`: ``plans`` and ``actions`` (the node's documents, in arrival order),
    ``seen_poses[k]`` / ``seen_status[k]`` (the newest pose of each object and the latest status
    document published before the clock of the k-th cycle; ``cycle_stamps[k]`` its boundary, s)."""

    def __init__(
        self,
        graph: RosGraph,
        fixture: Fixture,
        rate: float = 10.0,
        settle: float = 0.05,
        cycle_timeout: float = 60.0,
    ) -> None:
        self.graph, self.fixture = graph, fixture
        self.rate, self.settle, self.cycle_timeout = rate, settle, cycle_timeout
        self.plans: list[dict[str, Any]] = []
        self.actions: list[dict[str, Any]] = []
        self.seen_poses: list[dict[str, BlockPose]] = []
        self.seen_status: list[dict[str, Any] | None] = []
        self.cycle_stamps: list[float] = []
        graph.subscribe("/dlgp/plan", String, callback=self._on_plan, keep_all=False)
        graph.subscribe("/dlgp/action", String, callback=self._on_action, keep_all=False)
        self._pubs = {
            "/clock": graph.publisher("/clock", Clock),
            "/dlgp/block_poses": graph.publisher("/dlgp/block_poses", MarkerArray),
            "/dlgp/action_status": graph.publisher("/dlgp/action_status", String),
        }
        recorded = [p["plan_id"] for p in fixture.plans if p.get("plan_id")]
        self.recorded_prefix = plan_id_prefix(recorded[0]) if recorded else None
        self.replay_prefix: str | None = None

    def _on_plan(self, msg: String) -> None:
        doc = json.loads(msg.data)
        self.plans.append(doc)
        if self.replay_prefix is None and doc.get("plan_id"):
            self.replay_prefix = plan_id_prefix(doc["plan_id"])

    def _on_action(self, msg: String) -> None:
        self.actions.append(json.loads(msg.data))

    def connect(self, timeout: float = 60.0) -> bool:
        """Wait until the node subscribes to every input and publishes its outputs (it must be the only
        one that does)."""
        node = self.graph.node

        def connected() -> bool:
            return all(p.get_subscription_count() > 0 for p in self._pubs.values()) and all(
                node.count_publishers(t) > 0 for t in OUTPUTS
            )

        if not self.graph.spin_until(connected, timeout):
            return False
        self.graph.spin_for(0.5)  # the node's readers match our writers, too
        others = {t: node.count_publishers(t) for t in OUTPUTS if node.count_publishers(t) != 1}
        assert not others, f"another node publishes in this domain: {others} publishers"
        return True

    def _status_for_replay(self, item: BagMessage) -> tuple[String, dict[str, Any]]:
        doc = json.loads(item.msg.data)
        action = doc.get("action")
        if action is not None and self.recorded_prefix is not None and self.replay_prefix is not None:
            number = action["plan_id"].rsplit("-", 1)[1]
            if plan_id_prefix(action["plan_id"]) == self.recorded_prefix:
                action["plan_id"] = f"{self.replay_prefix}-{number}"
        return String(data=json.dumps(doc)), doc

    def _await_cycle(self, clock: Clock, plans: int, stamp: float) -> None:
        """Wait for the ``plans``-th plan, the clock published again each second meanwhile: the same
        time again starts no cycle, and it gets through a clock message lost before the node's
        subscription matched (the first one, volatile QoS)."""
        end = time.monotonic() + self.cycle_timeout
        while not self.graph.spin_until(lambda: len(self.plans) >= plans, min(1.0, end - time.monotonic())):
            assert time.monotonic() < end, (
                f"no plan for the cycle at {stamp:.3f} s within {self.cycle_timeout:g} s "
                f"({len(self.plans)} plans so far)"
            )
            self._pubs["/clock"].publish(clock)

    def clock_ns(self) -> list[int]:
        """The clock times published (ns): the recorded cycles' stamps (the recorded node's ``now``),
        and the recorded clocks but those of a cycle's period before that cycle's stamp (so that the
        replayed cycle runs at the recorded one's time, not at the first recorded clock of its period:
        the recording misses some clock messages, and the node read its clock late at times). The
        clock starts at the first recorded cycle: the recording may begin after the node's first
        cycles, whose plans it does not hold."""
        period_ns = round(NS_PER_S / self.rate)
        cycles = {round(float(p["stamp"]) * NS_PER_S) for p in self.fixture.plans}
        first_of_period = {t // period_ns: t for t in sorted(cycles, reverse=True)}
        start = min(cycles, default=0)
        recorded = {
            m.t_ns
            for m in self.fixture.inputs
            if m.topic == "/clock" and m.t_ns >= max(start, first_of_period.get(m.t_ns // period_ns, 0))
        }
        return sorted(cycles | recorded)

    def schedule(self) -> Iterator[tuple[int, BagMessage | int]]:
        """What is published, in order, with its time (ns): the inputs (the recorded message) and the
        clock (its time, :meth:`clock_ns`)."""
        inputs = [(delivery_ns(m), 1, i, m) for i, m in enumerate(self.fixture.inputs) if m.topic != "/clock"]
        clocks = [(t, 0, 0, t) for t in self.clock_ns()]
        for t_ns, _, _, item in sorted(inputs + clocks, key=lambda x: x[:3]):
            yield t_ns, item

    def run(self) -> None:
        """Publish every input in lock-step with the node's cycles (raises AssertionError if a cycle's
        plan does not come within ``cycle_timeout``)."""
        period_ns = round(NS_PER_S / self.rate)
        poses: dict[str, BlockPose] = {}
        status: dict[str, Any] | None = None
        last_cycle = 0
        for t_ns, item in self.schedule():
            if isinstance(item, int):
                cycle = t_ns // period_ns
                if cycle > last_cycle:
                    self.graph.spin_for(self.settle)
                    self.seen_poses.append(dict(poses))
                    self.seen_status.append(status)
                    self.cycle_stamps.append(t_ns / NS_PER_S)
                expected = len(self.plans) + 1
                clock = Clock(clock=Time(sec=t_ns // NS_PER_S, nanosec=t_ns % NS_PER_S))
                self._pubs["/clock"].publish(clock)
                if cycle > last_cycle:
                    last_cycle = cycle
                    self._await_cycle(clock, expected, t_ns / NS_PER_S)
            elif item.topic == "/dlgp/block_poses":
                for pose in from_marker_array(item.msg)[0]:
                    if pose.name not in poses or pose.stamp >= poses[pose.name].stamp:
                        poses[pose.name] = pose
                self._pubs[item.topic].publish(item.msg)
            elif item.topic == "/dlgp/action_status":
                msg, doc = self._status_for_replay(item)
                if status is None or doc["stamp"] >= status["stamp"]:
                    status = doc
                self._pubs[item.topic].publish(msg)
            self.graph.executor.spin_once(timeout_sec=0.0)
        self.graph.spin_for(0.5)  # the last cycle's action


@dataclass(frozen=True)
class MadePlan:
    """A plan the replayed node made: its first document, the cycle index, and the state rebuilt for
    that cycle (None: the rules build none from what the node had, ``reason`` says why)."""

    doc: dict[str, Any]
    cycle: int
    state: WorldState | None
    reason: str


def plans_made(problem: Problem, replay: LockstepReplay) -> list[MadePlan]:
    """Each solved plan of the replay with the perceived state it was made from, rebuilt cycle by cycle
    by the documented rules (docs/planner-node.md, "One cycle", step 1) from what the replay had
    published before each cycle: :func:`~dlgp_planner.perceived_state.perceive_state` on the newest pose
    of each object, the hand's contents and TCP of the latest status; and "done, not yet seen": when the
    status says the plan's current action is done and its object (not in the hand) has not been seen
    since, the object is believed where the plan puts it (stamped with the status's time; a newer
    belief replaces an older one) until a pose at least as new arrives; during the grasp of a pick or a
    move the hand is taken to hold the grasped object."""
    made: list[MadePlan] = []
    beliefs: dict[str, BlockPose] = {}
    plan: tuple[dict[str, Any], list[WorldState]] | None = None  # the node's plan before the cycle
    for k, doc in enumerate(replay.plans):
        poses, status = replay.seen_poses[k], replay.seen_status[k]
        action = None if status is None else status["action"]
        holds = None if status is None else status["hand"]["holds"]
        if (
            status is not None
            and action is not None
            and status["state"] == "executing"
            and status.get("phase") == "grasp"
            and action["kind"] in ("pick", "move")
        ):
            holds = action["object"]  # a grasp under way ends with the object in the hand
        if plan is not None and action is not None and status is not None and status["state"] == "done":
            current, states = plan
            seq = current["seq"]
            if (action["plan_id"], action["seq"]) == (current["plan_id"], seq) and seq < len(states) - 1:
                obj = current["actions"][seq]["object"]
                seen = poses.get(obj)
                if holds != obj and (seen is None or seen.stamp < status["stamp"]):
                    expected = poses_of_state(states[seq + 1], status["stamp"]).get(obj)
                    older = beliefs.get(obj)
                    if expected is not None and (older is None or older.stamp < expected.stamp):
                        beliefs[obj] = expected  # a newer belief replaces an older one
        for name, belief in list(beliefs.items()):
            if name in poses and poses[name].stamp >= belief.stamp:
                del beliefs[name]
        ee = None if status is None else status.get("ee")
        hand_xy = None if ee is None else (float(ee[0]), float(ee[1]))
        perceived = perceive_state(problem, {**poses, **beliefs}, doc["stamp"], holds, hand_xy=hand_xy)
        if doc["status"] == "solved" and doc["plan_id"] not in {m.doc["plan_id"] for m in made}:
            made.append(MadePlan(doc, k, perceived.state, perceived.reason))
            states = [] if perceived.state is None else [perceived.state]
            for step in parse_plan(doc)[1]:
                if states:
                    states.append(states[-1].apply(step))
            plan = (doc, states)
        elif doc["status"] == "solved" and plan is not None:
            plan = (doc, plan[1])  # same plan, maybe advanced
        elif doc["monitor"]["verdict"] == "replan":
            plan = None  # DTS found no plan: the node dropped its plan
    return made
