"""ArUco marker detection in one grey image (OpenCV >= 4.7 ``cv2.aruco.ArucoDetector`` API).

A second look: OpenCV's detector (5.1 here) can reject a marker in the whole image that it reads in
a crop around it, depending on what else the image holds (closed loop, Tower-8 seed 1: B's top marker,
alone on the table at the image's edge, was read until A's marker came into view on the tower, 0.4 m
away, and never again; the pixels around B did not change). So every group of rejected candidates
that lies away from the markers found is looked at again in a crop around it
(:meth:`MarkerDetector.detect`, :data:`SECOND_LOOKS` at most, largest first).

Corners are in px (OpenCV convention: origin at the centre of the top-left pixel), in the order of the
marker's own picture: top-left, top-right, bottom-right, bottom-left. In the marker frame (x right, y up
in the picture, z out of the printed face) they are (-s/2, s/2), (s/2, s/2), (s/2, -s/2), (-s/2, -s/2), the
order that ``SOLVEPNP_IPPE_SQUARE`` expects.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from dlgp_perception.corner_refinement import refine_quads

SECOND_LOOKS = 8
"""At most this many crops around rejected candidates are searched again per image."""
SECOND_LOOK_MARGIN = 1.0
"""A crop reaches this many candidate sides beyond the candidate's edges, each way (half-size at
least :data:`SECOND_LOOK_MIN_PX`): three sides across for the default."""
SECOND_LOOK_MIN_PX = 24
"""Least half-size (px) of a second-look crop."""


class DetectorError(ValueError):
    """A detector that cannot be built (unknown dictionary, bad parameter)."""


@dataclass(frozen=True)
class MarkerDetection:
    """One marker seen in an image: its id and its 4 corners (4 x 2, px, picture order TL TR BR BL)."""

    marker_id: int
    corners: np.ndarray

    @property
    def min_edge_px(self) -> float:
        """Length (px) of the shortest of the four sides (small for a marker seen at a grazing angle)."""
        c = self.corners
        return float(np.min(np.linalg.norm(c - np.roll(c, -1, axis=0), axis=1)))


def distinct_markers(
    quads: np.ndarray, ids: np.ndarray, wanted: frozenset[int] | None, tolerance_px: float = 2.0
) -> np.ndarray:
    """Indices of the candidates to keep, sorted by id then size: of the quads (Q x 4 x 2, px) of one id
    whose centres are within ``tolerance_px`` (one marker found at several thresholds), the largest;
    ids outside ``wanted`` (when given) are dropped."""
    centres = quads.mean(axis=1)
    perimeter = np.linalg.norm(quads - np.roll(quads, -1, axis=1), axis=2).sum(axis=1)
    order = np.lexsort((-perimeter, ids))
    kept: list[int] = []
    for i in order:
        if wanted is not None and int(ids[i]) not in wanted:
            continue
        same = [k for k in kept if ids[k] == ids[i]]
        if not same or np.min(np.linalg.norm(centres[same] - centres[i], axis=1)) > tolerance_px:
            kept.append(int(i))
    return np.array(kept, dtype=int)


def aruco_dictionary(name: str) -> cv2.aruco.Dictionary:
    """The predefined dictionary called ``name`` (for example ``"DICT_4X4_50"``)."""
    code = getattr(cv2.aruco, name, None)
    if not name.startswith("DICT_") or not isinstance(code, int):
        raise DetectorError(f"unknown ArUco dictionary {name!r}")
    return cv2.aruco.getPredefinedDictionary(code)


class MarkerDetector:
    """Finds the markers of one dictionary in grey images, corners refined to sub-pixel accuracy.

    ``ids`` restricts the output to the markers of the scene (an id outside it is a decoding error).
    ``refinement`` is ``"edges"`` (ArUco's sub-pixel corners, then the border-edge fit of
    :mod:`dlgp_perception.corner_refinement`, the default and the most accurate), ``"subpix"`` (ArUco's
    grey-level corner refinement only), ``"contour"``, ``"apriltag"`` or ``"none"``;
    ``refine_window_px`` is the half-size (px) of ArUco's sub-pixel search window; ``margin`` the width of
    the white margin around each marker as a fraction of the marker's side (0.125 for a marker covering
    0.8 of its face).
    """

    def __init__(
        self,
        dictionary: str = "DICT_4X4_50",
        ids: Iterable[int] | None = None,
        refinement: str = "edges",
        refine_window_px: int = 3,
        margin: float = 0.125,
    ) -> None:
        methods = {
            "edges": cv2.aruco.CORNER_REFINE_SUBPIX,
            "subpix": cv2.aruco.CORNER_REFINE_SUBPIX,
            "contour": cv2.aruco.CORNER_REFINE_CONTOUR,
            "apriltag": cv2.aruco.CORNER_REFINE_APRILTAG,
            "none": cv2.aruco.CORNER_REFINE_NONE,
        }
        if refinement not in methods:
            raise DetectorError(f"unknown corner refinement {refinement!r}, one of {sorted(methods)}")
        if refine_window_px < 1:
            raise DetectorError(f"refine_window_px must be >= 1, got {refine_window_px}")
        params = cv2.aruco.DetectorParameters()
        params.cornerRefinementMethod = methods[refinement]
        params.cornerRefinementWinSize = int(refine_window_px)
        params.cornerRefinementMaxIterations = 50
        params.cornerRefinementMinAccuracy = 0.01
        # Markers of a few cm seen from about a metre are 15-40 px wide: accept small ones.
        params.minMarkerPerimeterRate = 0.02
        # A block's top and side markers share an edge; ArUco's own filter of close markers may drop the
        # top one and keep a sliver of a side. Close candidates are merged here instead (distinct_markers).
        params.minMarkerDistanceRate = 0.0
        self.dictionary_name = dictionary
        self.refinement = refinement
        dictionary_obj = aruco_dictionary(dictionary)
        self.cells = int(dictionary_obj.markerSize) + 2
        self.margin_cells = margin * self.cells
        self.ids = None if ids is None else frozenset(int(i) for i in ids)
        self._detector = cv2.aruco.ArucoDetector(dictionary_obj, params)

    def detect(self, grey: np.ndarray) -> list[MarkerDetection]:
        """All markers in a 2-D uint8 image, sorted by id (an id may appear on several faces of a block),
        with a second look around the rejected candidates (see the module docstring)."""
        if grey.ndim != 2 or grey.dtype != np.uint8:
            raise ValueError(f"detect() needs a 2-D uint8 image, got {grey.dtype} {grey.shape}")
        corners, ids, rejected = self._detector.detectMarkers(grey)
        found = [np.asarray(corners, dtype=float).reshape(-1, 4, 2)] if ids is not None and len(ids) else []
        found_ids = [np.asarray(ids).reshape(-1)] if found else []
        for quads, crop_ids in self._second_looks(grey, found[0] if found else np.zeros((0, 4, 2)), rejected):
            found.append(quads)
            found_ids.append(crop_ids)
        if not found:
            return []
        quads = np.concatenate(found)
        marker_ids = np.concatenate(found_ids)
        keep = distinct_markers(quads, marker_ids, self.ids)
        quads, marker_ids = quads[keep], marker_ids[keep]
        if self.refinement == "edges" and len(quads):
            quads = refine_quads(grey, quads, cells=self.cells, margin_cells=self.margin_cells)
        return [MarkerDetection(int(m), q) for q, m in zip(quads, marker_ids, strict=True)]

    def _second_looks(
        self, grey: np.ndarray, found: np.ndarray, rejected: Sequence[np.ndarray]
    ) -> list[tuple[np.ndarray, np.ndarray]]:
        """The markers (quads in the image's px, ids) read in crops around the groups of ``rejected``
        candidates whose centre is farther than a side from every marker ``found`` (a rejected
        candidate next to a found marker is its white margin or a second contour of it)."""
        if not len(rejected):
            return []
        cands = np.asarray(rejected, dtype=float).reshape(-1, 4, 2)
        centres = cands.mean(axis=1)
        sides = np.linalg.norm(cands - np.roll(cands, -1, axis=1), axis=2).mean(axis=1)
        found_centres = found.mean(axis=1) if len(found) else np.zeros((0, 2))
        groups: list[tuple[np.ndarray, float]] = []
        for i in np.argsort(-sides):
            c, side = centres[i], float(sides[i])
            if len(found_centres) and np.min(np.linalg.norm(found_centres - c, axis=1)) <= side:
                continue
            if any(np.linalg.norm(g - c) <= max(gs, side) for g, gs in groups):
                continue
            groups.append((c, side))
        out = []
        h, w = grey.shape
        for centre, side in groups[:SECOND_LOOKS]:
            half = max(SECOND_LOOK_MIN_PX, math.ceil(side * (0.5 + SECOND_LOOK_MARGIN)))
            x0, y0 = max(0, int(centre[0]) - half), max(0, int(centre[1]) - half)
            x1, y1 = min(w, int(centre[0]) + half + 1), min(h, int(centre[1]) + half + 1)
            corners, ids, _ = self._detector.detectMarkers(np.ascontiguousarray(grey[y0:y1, x0:x1]))
            if ids is None or not len(ids):
                continue
            quads = np.asarray(corners, dtype=float).reshape(-1, 4, 2) + np.array([x0, y0], dtype=float)
            near = np.linalg.norm(quads.mean(axis=1) - centre, axis=1) <= side
            if np.any(near):
                out.append((quads[near], np.asarray(ids).reshape(-1)[near]))
        return out
