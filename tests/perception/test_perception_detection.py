"""Marker detection on synthetic renders: accurate corners, and garbage images rejected without a crash."""

from __future__ import annotations

from pathlib import Path

import imageio.v2 as imageio
import numpy as np
import pytest
from dlgp_perception.detector import DetectorError, MarkerDetector
from dlgp_perception.image_input import ImageError, decode_image, is_blank
from support.perception_scenes import LAYOUT, scattered, scene_of, synthetic_blocks, top_down_camera
from support.synthetic_images import render


def _corner_errors(refinement: str, seeds: range) -> np.ndarray:
    """Corner errors (px) of all top markers of random table scenes seen from the top-down camera."""
    scene = scene_of([0.05, 0.04, 0.07, 0.03, 0.06])
    camera = top_down_camera()
    detector = MarkerDetector(refinement=refinement, ids=range(5))
    errors = []
    for seed in seeds:
        poses = scattered(scene, np.random.default_rng(seed))
        blocks = synthetic_blocks(scene, poses)
        image = render(camera, blocks, LAYOUT, noise_sigma=2.0, seed=seed)
        found = {d.marker_id: d for d in detector.detect(image) if d.min_edge_px > 12}
        assert set(found) == set(range(5)), f"seed {seed}: found {sorted(found)}"
        for block in blocks:
            top = LAYOUT.faces(block.size, block.height)[0]
            truth = camera.project(top.corners_block() @ block.rotation().T + np.array(block.position))
            errors.append(np.linalg.norm(found[block.marker_id].corners - truth, axis=1))
    return np.concatenate(errors)


def test_edge_refinement_beats_arucos_subpixel_corners() -> None:
    edges = _corner_errors("edges", range(6))
    subpix = _corner_errors("subpix", range(6))
    # Measured: edges median ~0.03 px, ArUco's subpix ~0.5 px (biased inward, scattered along the border).
    assert np.median(edges) < 0.1
    assert np.percentile(edges, 95) < 0.25
    assert np.median(subpix) > 3 * np.median(edges)


def test_only_the_scenes_ids_are_reported() -> None:
    scene = scene_of([0.05, 0.05, 0.05])
    camera = top_down_camera()
    image = render(camera, synthetic_blocks(scene, scattered(scene, np.random.default_rng(0))), LAYOUT)
    assert {d.marker_id for d in MarkerDetector(ids=[0, 2]).detect(image)} == {0, 2}


def test_unknown_dictionary_and_refinement_are_errors() -> None:
    with pytest.raises(DetectorError):
        MarkerDetector("DICT_9X9_7")
    with pytest.raises(DetectorError):
        MarkerDetector(refinement="magic")


@pytest.mark.parametrize(
    "image",
    [
        np.zeros((480, 640), np.uint8),
        np.full((480, 640), 255, np.uint8),
        np.random.default_rng(0).integers(0, 256, (480, 640), dtype=np.uint8),
        (np.random.default_rng(1).random((480, 640)) > 0.5).astype(np.uint8) * 255,
    ],
    ids=["black", "white", "noise", "salt-and-pepper"],
)
def test_garbage_images_give_no_markers(image: np.ndarray) -> None:
    assert MarkerDetector(ids=range(50)).detect(image) == []


def test_detect_rejects_non_grey_input() -> None:
    with pytest.raises(ValueError):
        MarkerDetector().detect(np.zeros((480, 640, 3), np.uint8))
    with pytest.raises(ValueError):
        MarkerDetector().detect(np.zeros((480, 640), np.float32))


def test_decode_rgb_bgr_mono_and_padded_rows() -> None:
    rgb = np.zeros((4, 5, 3), np.uint8)
    rgb[..., 0] = 200  # red
    grey_rgb = decode_image(5, 4, "rgb8", 15, rgb.tobytes())
    grey_bgr = decode_image(5, 4, "bgr8", 15, rgb.tobytes())
    assert (
        grey_rgb.shape == (4, 5) and grey_rgb[0, 0] > grey_bgr[0, 0]
    )  # byte 0 is red (weight 0.299) or blue (0.114)
    padded = np.zeros((4, 8), np.uint8)
    padded[:, :5] = 77
    assert np.all(decode_image(5, 4, "mono8", 8, padded.tobytes()) == 77)
    assert is_blank(np.zeros((4, 5), np.uint8)) and not is_blank(np.arange(20, dtype=np.uint8).reshape(4, 5))


@pytest.mark.parametrize(
    ("width", "height", "encoding", "step", "size", "expected", "reason"),
    [
        (640, 480, "yuv422", 1280, 640 * 480 * 2, None, "unsupported encoding"),
        (640, 480, "16UC1", 1280, 640 * 480 * 2, None, "unsupported encoding"),
        (640, 480, "rgb8", 1920, 100, None, "bytes"),
        (640, 480, "rgb8", 1000, 1000 * 480, None, "step"),
        (320, 240, "rgb8", 960, 960 * 240, (640, 480), "camera_info"),
        (0, 0, "mono8", 0, 0, None, "empty"),
    ],
)
def test_bad_frames_raise_image_error(
    width: int,
    height: int,
    encoding: str,
    step: int,
    size: int,
    expected: tuple[int, int] | None,
    reason: str,
) -> None:
    with pytest.raises(ImageError, match=reason):
        decode_image(width, height, encoding, step, bytes(size), expected)


FRAME = Path(__file__).resolve().parents[1] / "support" / "data" / "frames" / "tower-8-s1-parked.png"
"""A main-camera frame of a closed-loop run (Tower-8 seed 1, drop on the base, sim t = 44.6 s, the arm
parked at the ready pose): four top markers in view, A (id 0) on the tower, B (id 1) alone on the
table at the image's left edge, D (3) and H (7)."""


def test_a_marker_that_arucos_whole_image_pass_rejects_is_read_in_a_second_look() -> None:
    grey = imageio.imread(FRAME)
    assert grey.shape == (480, 640) and grey.dtype == np.uint8
    found = {d.marker_id: d.corners.mean(axis=0) for d in MarkerDetector(ids=range(8)).detect(grey)}
    assert set(found) == {0, 1, 3, 7}, sorted(found)
    # B's top marker where a detection in a crop around it alone puts it
    crop = np.ascontiguousarray(grey[240:400, 0:200])
    alone = {d.marker_id: d.corners.mean(axis=0) for d in MarkerDetector(ids=range(8)).detect(crop)}
    assert set(alone) == {1}, sorted(alone)
    assert np.linalg.norm(found[1] - (alone[1] + [0.0, 240.0])) < 0.05


def test_rejected_candidates_at_a_found_marker_get_no_second_look() -> None:
    grey = imageio.imread(FRAME)
    detector = MarkerDetector(ids=range(8))
    corners, _ids, rejected = detector._detector.detectMarkers(grey)
    found = np.asarray(corners, dtype=float).reshape(-1, 4, 2)
    looks = detector._second_looks(grey, found, rejected)
    # of the 14 rejected candidates, only B's lie away from every found marker: B is read once, in one
    # crop (the candidates around A, D and H are their margins and second contours, not looked at)
    read = [(int(i), q.mean(axis=0)) for quads, ids_ in looks for q, i in zip(quads, ids_, strict=True)]
    assert [i for i, _ in read] == [1], read
    # with no marker found, every group is looked at again and A, D and H are read in their crops too
    everything = detector._second_looks(grey, np.zeros((0, 4, 2)), rejected)
    assert {int(i) for _, ids_ in everything for i in ids_} >= {0, 1, 3, 7}
