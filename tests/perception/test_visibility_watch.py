"""The visibility watch: what each frame made of each block, and one line when a block stays unmeasured."""

from __future__ import annotations

import numpy as np
import pytest
from dlgp_perception.detector import MarkerDetection
from dlgp_perception.estimator import BlockPoseEstimator, FrameResult, ObjectFit
from dlgp_perception.fusion import FlatPose
from dlgp_perception.tracker import TrackedBlock
from dlgp_perception.visibility_watch import VisibilityWatch, frame_outcomes
from support.perception_scenes import LAYOUT, scattered, scene_of, synthetic_blocks, top_down_camera
from support.synthetic_images import render

POSE = FlatPose(0.5, 0.0, 0.025, 0.0)


def track(name: str, seen: bool) -> TrackedBlock:
    return TrackedBlock(name, 0, 0.05, 0.05, POSE, "table", 0.0 if seen else None, seen)


def detection(marker_id: int, side_px: float) -> MarkerDetection:
    square = np.array([[0.0, 0.0], [side_px, 0.0], [side_px, side_px], [0.0, side_px]])
    return MarkerDetection(marker_id, square + 100.0)


def test_each_outcome_is_told_apart() -> None:
    ids = {"M": 0, "H": 1, "R": 2, "S": 3, "N": 4}
    fit = ObjectFit("x", POSE, "table", 0.1, ("top",))
    result = FrameResult(
        stamp=1.0,
        tracks=[track("M", True), track("H", False), track("R", False), track("S", False), track("N", False)],
        detections=[detection(0, 30.0), detection(1, 30.0), detection(2, 30.0), detection(3, 5.0)],
        fits={"M": fit, "H": fit},
        rejected={"R": "reprojection error 3.20 px"},
        processing_s=0.0,
        processing_cpu_s=0.0,
    )
    assert frame_outcomes(result, ids, ids, min_side_px=8.0) == {
        "M": "measured",
        "H": "held back",
        "R": "rejected: reprojection error 3.20 px",
        "S": "too small",
        "N": "not found",
    }


def test_a_block_hidden_for_two_seconds_is_reported_once_and_again_when_seen() -> None:
    """Real renders through the estimator: B1 leaves the image at t = 1 s and comes back at t = 4 s."""
    camera = top_down_camera()
    scene = scene_of([0.05, 0.04, 0.06])
    poses = scattered(scene, np.random.default_rng(3))
    est = BlockPoseEstimator(scene, camera)  # type: ignore[arg-type]
    watch = VisibilityWatch({o.name: o.marker_id for o in scene.objects}, est.config.min_side_px)
    lines: list[tuple[float, str]] = []
    for k in range(51):
        t = 0.1 * k
        shown = {n: p for n, p in poses.items() if not (n == "B1" and 1.0 <= t < 4.0)}
        image = render(camera, synthetic_blocks(scene, shown), LAYOUT, noise_sigma=1.0, seed=k)  # type: ignore[arg-type]
        lines += [(t, line) for line in watch.update(est.process(image, t))]
    assert len(lines) == 2, lines
    (t_gap, gap), (t_back, back) = lines
    assert t_gap == pytest.approx(3.0) and gap.startswith("B1 not measured for 2.0 s (since t = 1.00 s)")
    assert "not found 21" in gap
    assert t_back == pytest.approx(4.0) and back == "B1 measured again after 3.0 s"
    assert watch.unmeasured() == {}


def test_a_clock_that_goes_back_restarts_the_gaps_and_a_bad_threshold_is_refused() -> None:
    ids = {"N": 4}
    watch = VisibilityWatch(ids, 8.0, unmeasured_s=1.0)

    def frame(t: float) -> FrameResult:
        return FrameResult(t, [track("N", False)], [], {}, {}, 0.0, 0.0)

    assert watch.update(frame(5.0)) == [] and watch.update(frame(5.5)) == []
    assert watch.update(frame(0.2)) == []  # sim restarted: the gap begins at 0.2 s, not 5.0 s
    assert watch.unmeasured() == {"N": 0.2}
    assert len(watch.update(frame(1.2))) == 1
    with pytest.raises(ValueError, match="unmeasured_s"):
        VisibilityWatch(ids, 8.0, unmeasured_s=0.0)
