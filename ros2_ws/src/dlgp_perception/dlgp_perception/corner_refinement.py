"""Sub-pixel marker corners from the four edges of the marker's black border.

ArUco's own corners of a 15-40 px marker are biased inward by about half a pixel and scattered by as much
along the border (measured in tests/perception). This module re-locates each of the four outer edges of
the black border: along the edge's normal it samples a grey profile at several stations, places the edge
where the profile's area between its dark and bright levels says a blurred step lies (robust to blur and
noise, unbiased for any symmetric blur), fits a straight line through the stations (total least squares)
and intersects adjacent lines. Pixels in px, OpenCV convention (origin at the centre of the top-left
pixel), corner order TL TR BR BL as ArUco reports them.
"""

from __future__ import annotations

import cv2
import numpy as np

#: Stations per edge, spread over the middle of the edge (corners themselves are blurred).
STATIONS = np.linspace(0.2, 0.8, 9)
#: Profile samples per station.
PROFILE_SAMPLES = 15
#: Stations where the edge's dark/bright contrast is below this (grey levels) are not used.
MIN_CONTRAST = 20.0


def _edge_lines(
    grey: np.ndarray, quads: np.ndarray, half_width: np.ndarray, dark_at: np.ndarray, bright_at: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Point and unit direction (Q x 4 x 2 each) of the line through each edge of each quad.

    Edge e of quad q is located within ``half_width[q, e]`` px of its current line; its dark and bright
    levels are the medians along the edge of the grey level ``dark_at`` px inside and ``bright_at`` px
    outside.
    """
    a = quads
    b = np.roll(quads, -1, axis=1)
    d = b - a
    length = np.linalg.norm(d, axis=2, keepdims=True)
    t = d / np.maximum(length, 1e-9)
    n = np.stack([t[..., 1], -t[..., 0]], axis=-1)
    centre = quads.mean(axis=1, keepdims=True)
    flip = np.sum((a - centre) * n, axis=2, keepdims=True) < 0.0
    n = np.where(flip, -n, n)  # outward normal of each edge
    u = np.linspace(-1.0, 1.0, PROFILE_SAMPLES)
    s = np.concatenate(
        [u * half_width[..., None], -dark_at[..., None], bright_at[..., None]], axis=-1
    )  # Q x 4 x (P + 2), signed offsets along n
    base = a[:, :, None, :] + STATIONS[None, None, :, None] * d[:, :, None, :]  # Q x 4 x S x 2
    pts = base[:, :, :, None, :] + s[:, :, None, :, None] * n[:, :, None, None, :]  # Q x 4 x S x P+2 x 2
    flat = pts.reshape(-1, 2).astype(np.float32)
    values = cv2.remap(
        grey,
        flat[:, 0].reshape(1, -1),
        flat[:, 1].reshape(1, -1),
        cv2.INTER_LINEAR,
        borderMode=cv2.BORDER_REPLICATE,
    )
    samples = values.reshape(pts.shape[:-1]).astype(float)  # Q x 4 x S x P+2
    prof = samples[..., :PROFILE_SAMPLES]
    # Levels: the darkest grey inside and the brightest outside the edge at each station (the edge's blur
    # may reach the fixed sampling points), medians along the edge.
    half = PROFILE_SAMPLES // 2
    inside = np.concatenate([prof[..., :half], samples[..., PROFILE_SAMPLES : PROFILE_SAMPLES + 1]], axis=-1)
    outside = np.concatenate([prof[..., half + 1 :], samples[..., PROFILE_SAMPLES + 1 :]], axis=-1)
    dark = np.median(inside.min(axis=-1), axis=-1)[..., None]  # Q x 4 x 1
    bright = np.median(outside.max(axis=-1), axis=-1)[..., None]
    contrast = np.broadcast_to(bright - dark, prof.shape[:-1])
    frac = np.clip((prof - dark[..., None]) / np.maximum(contrast[..., None], 1e-6), 0.0, 1.0)
    w = half_width[..., None]  # Q x 4 x 1
    ds = 2.0 * w / (PROFILE_SAMPLES - 1)
    # Trapezoidal area of the normalised profile over [-w, w]; a step at s0 gives w - s0.
    area = (frac[..., 1:] + frac[..., :-1]).sum(axis=-1) * 0.5 * ds
    s0 = w - area  # Q x 4 x S, signed offset of the edge along n
    edge_pts = base + s0[..., None] * n[:, :, None, :]
    good = (contrast > MIN_CONTRAST).astype(float)  # Q x 4 x S
    count = good.sum(axis=-1)  # Q x 4
    wsum = np.maximum(count, 1.0)[..., None]
    mean = (edge_pts * good[..., None]).sum(axis=2) / wsum  # Q x 4 x 2
    dev = (edge_pts - mean[:, :, None, :]) * good[..., None]
    sxx = (dev[..., 0] ** 2).sum(axis=-1)
    syy = (dev[..., 1] ** 2).sum(axis=-1)
    sxy = (dev[..., 0] * dev[..., 1]).sum(axis=-1)
    # Principal direction of the stations (total least squares line), oriented like the edge a -> b.
    angle = 0.5 * np.arctan2(2.0 * sxy, sxx - syy)
    direction = np.stack([np.cos(angle), np.sin(angle)], axis=-1)
    sign = np.where(np.sum(direction * t, axis=-1, keepdims=True) < 0.0, -1.0, 1.0)
    direction = direction * sign
    ok = (count >= 4)[..., None]
    point = np.where(ok, mean, a)
    direction = np.where(ok, direction, t)
    return point, direction


def refine_quads(
    grey: np.ndarray, quads: np.ndarray, cells: int = 6, margin_cells: float = 0.75, passes: int = 2
) -> np.ndarray:
    """Refined corners (Q x 4 x 2, px) of quads (Q x 4 x 2, px) of markers ``cells`` bits wide.

    ``cells`` is the marker's width in bits with its border (6 for a 4x4 dictionary), ``margin_cells`` the
    width of the white margin around the marker in cells. The dark level of an edge is read in the middle
    of the black border, the bright level in the middle of the white margin, and the profile spans the
    smaller of the two distances on each side; cell sizes are taken per edge from the two adjacent edges,
    so foreshortening is allowed for.
    """
    out = np.asarray(quads, dtype=float).reshape(-1, 4, 2).copy()
    if out.shape[0] == 0:
        return out
    for _ in range(passes):
        lengths = np.linalg.norm(np.roll(out, -1, axis=1) - out, axis=2)  # edge e: corner e -> e+1
        cell = 0.5 * (np.roll(lengths, 1, axis=1) + np.roll(lengths, -1, axis=1)) / cells
        dark_at = 0.5 * cell
        bright_at = 0.5 * margin_cells * cell
        half_width = np.clip(np.minimum(dark_at, bright_at), 0.8, 6.0)
        p, v = _edge_lines(grey, out, half_width, dark_at, bright_at)
        side = lengths.mean(axis=1)
        # Corner i is the meeting point of edge i-1 (corner i-1 -> i) and edge i (corner i -> i+1).
        p_prev, v_prev = np.roll(p, 1, axis=1), np.roll(v, 1, axis=1)
        A = np.stack([v_prev, -v], axis=-1)  # Q x 4 x 2 x 2
        rhs = p - p_prev
        det = A[..., 0, 0] * A[..., 1, 1] - A[..., 0, 1] * A[..., 1, 0]
        ok = np.abs(det) > 1e-3
        safe = np.where(ok, det, 1.0)
        lam = (rhs[..., 0] * A[..., 1, 1] - rhs[..., 1] * A[..., 0, 1]) / safe
        new = p_prev + lam[..., None] * v_prev
        moved = np.linalg.norm(new - out, axis=2)
        accept = ok & (moved < 0.25 * side[:, None])
        out = np.where(accept[..., None], new, out)
    return out
