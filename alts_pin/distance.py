"""Closest points between segments and from a segment to a box, batched in numpy, exactly.

What the clearance term needs from geometry: a capsule (a segment and a radius; a sphere when
the segment is a point) against another capsule — its signed distance is the segments' distance
minus both radii, exactly, also when they overlap — or against a box, where the segment's point
of least signed distance to the box is found exactly (below), minus the radius.

Points are component-first arrays (3, ...): x[0], x[1], x[2] are contiguous, so every step is a
handful of elementwise operations (numpy's reductions over a last axis of 3 are slow).
"""

from __future__ import annotations

import numpy as np

__all__ = ["box_sdf", "segment_box", "segments_closest"]

_EPS = 1e-12
_SIGNS = ((1, 1), (1, -1), (-1, 1), (-1, -1))


def dot(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """u · v over the first axis (3, ...)."""
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]


def segments_closest(
    a1: np.ndarray, b1: np.ndarray, a2: np.ndarray, b2: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Closest points (p1 on a1–b1, p2 on a2–b2), each (3, ...); segments may be points.

    Ericson, Real-Time Collision Detection, §5.1.9, with every branch as a `where`.
    """
    d1, d2, r = b1 - a1, b2 - a2, a1 - a2
    a, e, f = dot(d1, d1), dot(d2, d2), dot(d2, r)
    c, b = dot(d1, r), dot(d1, d2)
    point1, point2 = a <= _EPS, e <= _EPS
    safe_a, safe_e = np.where(point1, 1.0, a), np.where(point2, 1.0, e)
    # Two segments: s from the infinite lines (the middle where they are parallel), t from s,
    # and s again from t where t had to be clamped.
    denom = a * e - b * b
    crossing = denom > _EPS * a * e
    s = np.where(crossing, np.clip((b * f - c * e) / np.where(crossing, denom, 1.0), 0, 1), 0.5)
    t = (b * s + f) / safe_e
    s_at0, s_at1 = np.clip(-c / safe_a, 0, 1), np.clip((b - c) / safe_a, 0, 1)
    s = np.where(t < 0, s_at0, np.where(t > 1, s_at1, s))
    t = np.clip(t, 0, 1)
    # A point against a segment, or two points.
    s = np.where(point1, 0.0, np.where(point2, s_at0, s))
    t = np.where(point2, 0.0, np.where(point1, np.clip(f / safe_e, 0, 1), t))
    return a1 + s * d1, a2 + t * d2


def box_sdf(x: np.ndarray, half: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Signed distance (...) of points x (3, ...), in a box's frame, to the box of half sides
    `half` (3, ...): positive outside, minus the depth to the nearest face inside; and its
    gradient (3, ...), a unit vector in the box's frame."""
    q = np.abs(x) - half
    out = np.maximum(q, 0.0)
    norm_out = np.sqrt(dot(out, out))
    inner = np.maximum(q[0], np.maximum(q[1], q[2]))
    sign = np.where(x < 0, -1.0, 1.0)
    face = np.where(q[0] >= inner, 0, np.where(q[1] >= inner, 1, 2))
    grad_in = sign * (np.arange(3).reshape((3,) + (1,) * face.ndim) == face)
    grad = np.where(inner > 0, sign * out / np.maximum(norm_out, _EPS), grad_in)
    return np.where(inner > 0, norm_out, inner), grad


def _excess(x: np.ndarray, half: np.ndarray) -> np.ndarray:
    """How far each coordinate of x (3, ...) lies beyond the box (0 inside its slab), signed."""
    return x - np.clip(x, -half, half)


def segment_box(
    a: np.ndarray, b: np.ndarray, rotation: np.ndarray, centre: np.ndarray, half: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The point of the segment a–b (3, ...) of least signed distance to a box, that distance
    (...) and its gradient (3, ...), in the world.

    The box: `rotation` (3, 3, ...) and `centre` (3, ...) in the world, half sides `half`
    (3, ...). Outside the box the squared distance along the segment is a convex piecewise
    quadratic whose pieces end where a coordinate crosses a face's plane: its derivative is
    piecewise linear, so its root is found exactly between the two breakpoints around it.
    Where the segment enters the box, the depth is piecewise linear along it and its minimum is
    at one of its kinks (a coordinate at 0, or two faces at the same depth), all tried.
    """
    rel_a, rel_b = a - centre, b - centre
    la = np.einsum("ji...,j...->i...", rotation, rel_a)
    d = np.einsum("ji...,j...->i...", rotation, rel_b) - la
    s = _outside_minimum(la, d, half)
    local = la + s * d
    dist, grad = box_sdf(local, half)
    inside = np.flatnonzero(dist.ravel() <= _EPS)
    if inside.size:  # few: a capsule axis in a box; its deepest point is at a kink of the depth
        flat = [arr.reshape(3, -1)[:, inside] for arr in (la, d, np.broadcast_to(half, la.shape))]
        s_in = _inside_minimum(*flat)
        s.reshape(-1)[inside] = s_in
        local = la + s * d
        dist, grad = box_sdf(local, half)
    point = centre + np.einsum("ij...,j...->i...", rotation, local)
    return point, dist, np.einsum("ij...,j...->i...", rotation, grad)


def _outside_minimum(la: np.ndarray, d: np.ndarray, half: np.ndarray) -> np.ndarray:
    """The s in [0, 1] of least distance from la + s·d to the box (any minimiser inside it)."""
    safe = np.where(np.abs(d) > _EPS, d, 1.0)
    cuts = [np.zeros_like(la[0]), np.ones_like(la[0])]
    for i in range(3):
        for side in (-1.0, 1.0):
            cut = (side * half[i] - la[i]) / safe[i]
            cuts.append(np.where(np.abs(d[i]) > _EPS, np.clip(cut, 0.0, 1.0), 0.0))
    s = np.stack(cuts)  # (8, ...)

    def slope(at: np.ndarray) -> np.ndarray:  # half the derivative of the squared distance
        return dot(d[:, None], _excess(la[:, None] + at[None] * d[:, None], half[:, None]))

    g = slope(s)
    lo = np.max(np.where(g <= 0, s, -1.0), axis=0)
    hi = np.min(np.where(g >= 0, s, 2.0), axis=0)
    lo_c, hi_c = np.clip(lo, 0.0, 1.0), np.clip(hi, 0.0, 1.0)
    g_lo, g_hi = slope(lo_c[None])[0], slope(hi_c[None])[0]
    step = g_hi - g_lo
    root = lo_c - g_lo * (hi_c - lo_c) / np.where(step > _EPS, step, 1.0)
    root = np.where(step > _EPS, np.clip(root, lo_c, hi_c), lo_c)
    return np.where(lo < 0, 0.0, np.where(hi > 1, 1.0, root))


def _inside_minimum(la: np.ndarray, d: np.ndarray, half: np.ndarray) -> np.ndarray:
    """The s in [0, 1] of least signed distance (deepest) of la + s·d (3, n) in the box."""
    safe = np.where(np.abs(d) > _EPS, d, 1.0)
    cuts = [np.zeros(la.shape[1]), np.ones(la.shape[1])]
    cuts += [np.where(np.abs(d[i]) > _EPS, -la[i] / safe[i], 0.0) for i in range(3)]
    for i, j in ((0, 1), (0, 2), (1, 2)):
        for si, sj in _SIGNS:  # si·x_i − h_i = sj·x_j − h_j along the segment
            rate = si * d[i] - sj * d[j]
            at = si * la[i] - sj * la[j] - half[i] + half[j]
            cuts.append(np.where(np.abs(rate) > _EPS, -at / np.where(rate != 0, rate, 1.0), 0.0))
    s = np.clip(np.stack(cuts), 0.0, 1.0)  # (17, n)
    depth = box_sdf(la[:, None] + s[None] * d[:, None], half[:, None])[0]
    return np.take_along_axis(s, np.argmin(depth, axis=0)[None], axis=0)[0]
