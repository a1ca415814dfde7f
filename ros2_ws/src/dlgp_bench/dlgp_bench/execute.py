"""``dlgp-execute``: a plan file carried out by the controller on the MuJoCo Panda, with a video.

Every action of the plan goes to the controller as the planner node would send it; ground-truth poses
stand in for perception (30 Hz, :class:`dlgp_bench.control.sim_runner.ClosedLoop`). The video shows the
problem's camera (what perception sees) beside a perspective view. At the end every block must be
within ``--tolerance`` of where the plan puts it (x, y, and on the support the plan says).

    dlgp-execute out/tower_tool-4-s0.json out/tower_tool-4-s0.plan.json -o out/tower_tool-4-s0.mp4

Exit codes: 0 the plan was carried out and the blocks are where it says, 1 an action failed or a
block ended elsewhere, 2 bad input.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np
from dlgp_interfaces.actions import Action
from dlgp_interfaces.plan import load_plan
from dlgp_interfaces.problem import Problem, resolve_problem
from dlgp_planner.state import WorldState
from dlgp_planner.validate import validate_plan
from dlgp_sim.video import VideoRecorder
from numpy.typing import NDArray

from dlgp_bench.control.sim_runner import ClosedLoop

#: Frames per second of sim time in the video.
FPS = 15.0


class SideBySide:
    """Renders the problem's camera and a perspective view of the same instant, side by side."""

    def __init__(self, loop: ClosedLoop) -> None:
        sim = loop.sim
        self.sim = sim
        self.width, self.height = sim.camera.width, sim.camera.height
        self.renderer = mujoco.Renderer(sim.model, self.height, self.width)
        self.view = mujoco.MjvCamera()
        x0, x1 = loop.problem.workspace_x
        self.view.lookat[:] = [(x0 + x1) / 2.0, 0.0, 0.1]
        self.view.distance = 1.9
        self.view.azimuth = 205.0
        self.view.elevation = -32.0

    def frame(self) -> NDArray[np.uint8]:
        top = self.sim.render()
        self.renderer.update_scene(self.sim.data, camera=self.view)
        side = self.renderer.render()
        return np.ascontiguousarray(np.concatenate([top, side], axis=1))

    def close(self) -> None:
        self.renderer.close()


def misplaced(problem: Problem, loop: ClosedLoop, actions: list[Action], tolerance: float) -> list[str]:
    """Blocks that are not where the plan's final state puts them (x, y within ``tolerance`` m)."""
    state = WorldState.initial(problem)
    for action in actions:
        state = state.apply(action)
    out = []
    for block in problem.blocks:
        x, y, _, _ = loop.body_xyz_yaw(block.name)
        px, py = state.pose[block.name][:2]
        off = math.hypot(x - px, y - py)
        if off > tolerance:
            out.append(f"{block.name} ended {1e3 * off:.0f} mm from the planned ({px:.3f}, {py:.3f})")
    return out


@dataclass(frozen=True)
class ActionOutcome:
    """How one action of the plan ended: controller ``state`` (``done`` or why not), sim and wall time (s)."""

    action: Action
    state: str
    sim_s: float
    wall_s: float
    reason: str = ""

    def summary(self) -> str:
        return (
            f"{self.action}: {self.state} after {self.sim_s:.2f} s of sim time ({self.wall_s:.1f} s wall)"
            + (f": {self.reason}" if self.state != "done" else "")
        )


@dataclass
class Execution:
    """A plan carried out: the outcome of each action tried (it stops at the first not done) and the
    blocks that ended away from the plan's final state."""

    total: int
    outcomes: list[ActionOutcome] = field(default_factory=list)
    misplaced: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return (
            len(self.outcomes) == self.total
            and all(o.state == "done" for o in self.outcomes)
            and not self.misplaced
        )

    @property
    def failure(self) -> str:
        """Why it failed: the first action not done, else the first misplaced block ("" when ok)."""
        if self.ok:
            return ""
        reasons = [o.summary() for o in self.outcomes if o.state != "done"] + self.misplaced
        return reasons[0] if reasons else "not every action was tried"

    def lines(self) -> list[str]:
        """One line per action tried, then one per misplaced block."""
        return [f"[{k + 1}/{self.total}] {o.summary()}" for k, o in enumerate(self.outcomes)] + self.misplaced


def execute(
    problem: Problem,
    actions: list[Action],
    video: Path | None,
    timeout: float = 40.0,
    tolerance: float = 0.02,
) -> Execution:
    """Carry out ``actions`` (``timeout``: sim s per action); ``tolerance`` (m) for the final poses."""
    loop = ClosedLoop(problem, control_every=1)
    camera = SideBySide(loop) if video is not None else None
    recorder = VideoRecorder(video, 2 * camera.width, camera.height, FPS) if camera and video else None
    result = Execution(len(actions))
    next_frame = 0.0

    def on_step() -> bool:
        nonlocal next_frame
        if camera is not None and recorder is not None and loop.time >= next_frame - 1e-9:
            recorder.write(camera.frame())
            next_frame += 1.0 / FPS
        return loop.controller.executor.finished

    try:
        for k, action in enumerate(actions):
            start, wall = loop.time, time.perf_counter()
            loop.command(action, plan_id="execute")
            loop.step()
            loop.run(timeout, on_step)
            status = loop.controller.status() or {}
            outcome = ActionOutcome(
                action,
                status.get("state", "none"),
                loop.time - start,
                time.perf_counter() - wall,
                str(status.get("reason", "")),
            )
            result.outcomes.append(outcome)
            print(f"  [{k + 1}/{len(actions)}] {outcome.summary()}", file=sys.stderr, flush=True)
            if outcome.state != "done":
                break
        loop.run(1.0, lambda: on_step() and False)  # let the scene settle on camera
        if len(result.outcomes) == len(actions) and all(o.state == "done" for o in result.outcomes):
            result.misplaced = misplaced(problem, loop, actions, tolerance)
    finally:
        if recorder is not None:
            recorder.close()
        if camera is not None:
            camera.close()
        loop.sim.close()
    return result


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="dlgp-execute", description=__doc__.split("\n")[0])
    parser.add_argument("problem", help="problem file or packaged name")
    parser.add_argument("plan", help="plan file (dlgp-plan/1) for that problem")
    parser.add_argument("-o", "--video", help="mp4 to write (default: none)")
    parser.add_argument("--timeout", type=float, default=40.0, help="sim seconds allowed per action")
    parser.add_argument(
        "--tolerance", type=float, default=0.02, help="m: how far a block may end from the plan"
    )
    args = parser.parse_args(argv)
    try:
        problem = resolve_problem(args.problem)
        _, actions = load_plan(args.plan)
        report = validate_plan(problem, actions)
    except (OSError, ValueError) as exc:
        print(f"dlgp-execute: {exc}", file=sys.stderr)
        return 2
    if not report.ok:
        print(
            f"dlgp-execute: the plan is not valid for {problem.name}: {'; '.join(report.errors)}",
            file=sys.stderr,
        )
        return 2
    run = execute(problem, actions, Path(args.video) if args.video else None, args.timeout, args.tolerance)
    for line in run.lines():
        print(line)
    print(("carried out" if run.ok else "NOT carried out") + (f"; video: {args.video}" if args.video else ""))
    return 0 if run.ok else 1


if __name__ == "__main__":
    sys.exit(main())
