"""The whole per-frame pipeline on synthetic renders: table scenes, a stack of three, bad frames."""

from __future__ import annotations

import math

import numpy as np
import pytest
from dlgp_perception.estimator import BlockPoseEstimator
from dlgp_perception.fusion import FlatPose
from dlgp_perception.marker_layout import MarkerLayout
from dlgp_perception.scene import BLOCK, MarkedObject, PerceptionScene
from support.perception_scenes import (
    LAYOUT,
    oblique_camera,
    scattered,
    scene_of,
    synthetic_blocks,
    top_down_camera,
    yaw_error,
)
from support.synthetic_images import render


@pytest.mark.parametrize("camera", [top_down_camera(), oblique_camera()], ids=["top-down", "oblique"])
def test_table_scenes_are_measured_to_a_millimetre(camera: object) -> None:
    scene = scene_of([0.05, 0.04, 0.07, 0.03, 0.06, 0.08])
    pos_err, yaw_err = [], []
    for seed in range(4):
        poses = scattered(scene, np.random.default_rng(seed))
        image = render(camera, synthetic_blocks(scene, poses), LAYOUT, noise_sigma=2.0, seed=seed)  # type: ignore[arg-type]
        est = BlockPoseEstimator(scene, camera)  # type: ignore[arg-type]
        result = est.process(image, 0.0)
        assert set(result.fits) == set(poses), result.rejected
        for name, fit in result.fits.items():
            truth = poses[name]
            assert fit.support == "table"
            pos_err.append(math.dist(fit.pose.as_array()[:3], truth.as_array()[:3]))
            if fit.faces[0] == "top":
                yaw_err.append(yaw_error(fit.pose.yaw, truth.yaw))
            else:  # side markers alone fix the yaw up to quarter turns, taken from the tracked yaw
                yaw_err.append(abs(math.remainder(fit.pose.yaw - truth.yaw, math.pi / 2.0)))
    assert np.median(pos_err) < 0.001 and max(pos_err) < 0.003
    assert math.degrees(max(yaw_err)) < 1.0


def test_a_stack_of_three_is_seen_from_its_top_block() -> None:
    heights = [0.05, 0.04, 0.06]
    scene = scene_of(heights)
    yaw = 0.3
    poses = {
        "B0": FlatPose(0.55, 0.2, 0.025, yaw),
        "B1": FlatPose(0.55, 0.2, 0.07, yaw),
        "B2": FlatPose(0.55, 0.2, 0.12, yaw),
    }
    # The tracker starts from the problem file: B1 on B0 and B2 on B1 as well.
    objects = tuple(
        MarkedObject(o.name, BLOCK, o.marker_id, o.size, o.height, poses[o.name], scale=o.scale)
        for o in scene.objects
    )
    scene = PerceptionScene(objects, scene.dictionary, scene.layout)
    camera = top_down_camera()
    image = render(camera, synthetic_blocks(scene, poses), LAYOUT, noise_sigma=2.0)
    result = BlockPoseEstimator(scene, camera).process(image, 1.0)
    assert set(result.fits) == {"B2"}  # the two lower tops are covered
    top = result.fits["B2"]
    assert top.support == "B1"
    assert math.dist(top.pose.as_array()[:3], poses["B2"].as_array()[:3]) < 0.001
    by_name = {t.name: t for t in result.tracks}
    assert by_name["B0"].last_seen is None and by_name["B0"].pose == poses["B0"]


def test_bad_frames_do_not_crash_and_keep_the_tracks() -> None:
    scene = scene_of([0.05, 0.05])
    camera = top_down_camera()
    poses = scattered(scene, np.random.default_rng(5))
    est = BlockPoseEstimator(scene, camera)
    est.process(render(camera, synthetic_blocks(scene, poses), LAYOUT), 0.0)
    before = {t.name: t.pose for t in est.tracker.blocks}
    rng = np.random.default_rng(0)
    for k, image in enumerate(
        [np.zeros((480, 640), np.uint8), rng.integers(0, 256, (480, 640), dtype=np.uint8)], start=1
    ):
        result = est.process(image, k / 30)
        assert result.fits == {} and all(not t.seen for t in result.tracks)
    assert {t.name: t.pose for t in est.tracker.blocks} == before
    with pytest.raises(ValueError):
        est.process(np.zeros((240, 320), np.uint8), 1.0)


def test_a_depth_bias_of_the_markers_is_learnt_from_supported_blocks() -> None:
    """Markers printed 2 % smaller than the model look 2 % farther: ~23 mm at 1.15 m, beyond the snap
    tolerance. The table-level blocks teach the estimator the scale; a block held in the air is then
    measured right too."""
    scene = scene_of([0.05, 0.04, 0.07, 0.03, 0.06, 0.08])
    camera = top_down_camera()
    printed = MarkerLayout(top_ratio=0.8 * 0.98, side_ratio=0.8)
    est = BlockPoseEstimator(scene, camera)
    rng = np.random.default_rng(9)
    for k in range(3):
        poses = scattered(scene, rng)
        while abs(poses["B3"].y) > 0.35:  # 0.25 m up, the camera sees less of the table's width
            poses = scattered(scene, rng)
        poses["B3"] = FlatPose(poses["B3"].x, poses["B3"].y, 0.25, poses["B3"].yaw)  # in the gripper
        image = render(camera, synthetic_blocks(scene, poses), printed, noise_sigma=2.0, seed=k)
        result = est.process(image, k / 30)
        assert set(result.fits) == set(poses), result.rejected
        for name, fit in result.fits.items():
            assert fit.support == (None if name == "B3" else "table")
            if k > 0:
                assert math.dist(fit.pose.as_array()[:3], poses[name].as_array()[:3]) < 0.002, name
    assert abs(est.depth_scale - 0.98) < 0.003
