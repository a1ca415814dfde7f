"""Where the scene's ArUco markers are printed: the facts that the simulator prints and perception reads.

Every block carries its problem-file ``marker_id`` on its top face and on its four sides, each marker's
side :data:`MARKER_FRACTION` of its face's shorter side (black border included), centred. The hook
carries :func:`tool_marker_id` on its elbow pad, with a block's layout. The dictionary is the problem's
``marker_dict`` (``DICT_4X4_50`` unless the file says otherwise).
"""

from __future__ import annotations

import re

from dlgp_interfaces.problem import Problem

MARKER_FRACTION = 0.8
"""Side of each printed marker as a fraction of its face's shorter side."""

_SPECIAL_SIZES = {
    "DICT_ARUCO_ORIGINAL": 1024,
    "DICT_APRILTAG_16H5": 30,
    "DICT_APRILTAG_25H9": 35,
    "DICT_APRILTAG_36H10": 2320,
    "DICT_APRILTAG_36H11": 587,
    "DICT_ARUCO_MIP_36H12": 250,
}


def dictionary_size(name: str) -> int:
    """Number of markers in OpenCV's predefined dictionary ``name`` (ids are ``0 .. size-1``).

    ``DICT_NxN_K`` holds K markers; the AprilTag and original ArUco sets are listed. ValueError for a
    name that is none of OpenCV's predefined dictionaries.
    """
    match = re.fullmatch(r"DICT_[4-7]X[4-7]_(50|100|250|1000)", name)
    if match:
        return int(match.group(1))
    size = _SPECIAL_SIZES.get(name.upper())
    if size is None:
        raise ValueError(f"unknown ArUco dictionary {name!r}")
    return size


def tool_marker_id(problem: Problem) -> int:
    """ArUco id printed on the hook: ``problem.extra["tool_marker_id"]``, else the dictionary's last id."""
    value = problem.extra.get("tool_marker_id")
    if value is None:
        return dictionary_size(problem.marker_dict) - 1
    return int(value)
