"""The mat's geometry: the arrangements of straight fibres in the box, the aligned grid, the layers,
and the solid fraction of the fibres' union (Monte Carlo). Coordinates as in
:mod:`pdnet.scenes.networks`: x across (2W), y the load direction (2L), z the thickness t. SI."""
from __future__ import annotations

import itertools
import math

import numpy as np
from scipy.spatial import cKDTree

__all__ = ["ARRANGEMENTS"]

#: the mat arrangements of :func:`fibre_mat`
ARRANGEMENTS = ("random3d", "random2d", "aligned")


def _clip(p, u, box):
    """The chord of the line p + t u inside the box [0, box]: (start, end) or None."""
    lo, hi = -np.inf, np.inf
    for k in range(3):
        if abs(u[k]) < 1e-15:
            if not (0.0 <= p[k] <= box[k]):
                return None
            continue
        t0, t1 = (0.0 - p[k]) / u[k], (box[k] - p[k]) / u[k]
        lo, hi = max(lo, min(t0, t1)), min(hi, max(t0, t1))
    if hi - lo <= 0:
        return None
    return p + lo * u, p + hi * u


def _layers(t, d):
    """z of the fibre layers: touching layers (spacing d), centred in the thickness."""
    nl = max(1, int(math.floor(t / d + 1e-9)))
    return (t - nl * d) / 2.0 + d / 2.0 + d * np.arange(nl)


def _fibre_stream(arrangement, box, d, gen, spread):
    """An endless stream of fibres (start, end) of the arrangement, drawn from ``gen``."""
    layers = _layers(box[2], d)
    axis_cycle = 0
    while True:
        if arrangement == "random3d":
            # the paper's rule: a random point on a face to a random point on the opposite face,
            # the three face pairs in turn; kept d/2 inside the faces the fibre does not join
            a = axis_cycle % 3
            axis_cycle += 1
            inner = np.array([min(d / 2, b / 2) for b in box])
            p = inner + gen.uniform(0, 1, 3) * (box - 2 * inner)
            q = inner + gen.uniform(0, 1, 3) * (box - 2 * inner)
            p[a], q[a] = 0.0, box[a]
            yield p, q
            continue
        z = layers[gen.integers(layers.size)]
        if arrangement == "random2d":
            th = gen.uniform(0.0, math.pi)
        else:
            th = math.pi / 2 + math.radians(spread) * gen.standard_normal() if spread > 0 else math.pi / 2
        u = np.array([math.cos(th), math.sin(th), 0.0])
        p = np.array([gen.uniform(0, box[0]), gen.uniform(0, box[1]), z])
        chord = _clip(p, u, np.array([box[0], box[1], box[2]]))
        if chord is not None:
            yield chord


def _aligned_grid(box, d, phi):
    """Straight fibres along y on a grid of the layers (no two touch): (starts, ends).

    ``round(phi 2W t / A)`` fibres, spread over the layers as evenly as whole fibres go, on a pitch
    ``p = 2W / (most per layer)``; neighbouring layers are staggered by half a pitch (at
    ``(k + 1/4) p`` and ``(k + 3/4) p``, so every fibre lies inside the width), a single layer
    sits at ``(k + 1/2) p``.
    """
    layers = _layers(box[2], d)
    A = math.pi * d * d / 4
    nf = max(1, int(round(phi * box[0] * box[2] / A)))
    nl = layers.size
    counts = [nf // nl + (1 if li < nf % nl else 0) for li in range(nl)]
    per = max(counts)
    if box[0] / per < d:
        raise ValueError(f"aligned mat: {nf} fibres of d = {d:.3g} m do not fit side by side in "
                         f"{nl} layer(s) of width {box[0]:.3g} m (phi {phi} too high)")
    starts, ends = [], []
    for li, (z, m) in enumerate(zip(layers, counts)):
        shift = 0.5 if nl == 1 else 0.25 + 0.5 * (li % 2)
        for x in (np.arange(m) + shift) * box[0] / per:
            starts.append([x, 0.0, z])
            ends.append([x, box[1], z])
    return np.array(starts), np.array(ends)


def _union_fraction(P, Q, d, box, gen, n_samples):
    """The solid fraction of the union of the fibres, its error, and the fraction of fibre volume shared.

    Sum of the fibres' volumes ``S = A sum l`` (exact) and, by Monte Carlo, the fraction ``m`` of the
    union covered by two or more fibres: the union is ``S / (1 + m)`` when no point is in three.
    """
    # the fibres as chains of spheres of radius d/2 every d/4 along the axis (a union within 1 %)
    L = np.linalg.norm(Q - P, axis=1)
    npts = np.maximum(2, np.ceil(L / (0.25 * d)).astype(np.int64) + 1)
    fid = np.repeat(np.arange(P.shape[0]), npts)
    start = np.repeat(np.cumsum(npts) - npts, npts)
    frac = (np.arange(fid.size) - start) / (npts[fid] - 1)
    axis_pts = P[fid] + frac[:, None] * (Q[fid] - P[fid])
    tree = cKDTree(axis_pts)
    x = gen.uniform(0, 1, (n_samples, 3)) * box
    hits = tree.query_ball_point(x, 0.5 * d)
    # a sample is inside when a sphere holds it, shared when the spheres holding it are of two fibres
    # or more (their fibre ids not all the same: min != max over its hits)
    counts = np.fromiter(map(len, hits), dtype=np.int64, count=n_samples)
    held = np.flatnonzero(counts)
    ids = fid[np.fromiter(itertools.chain.from_iterable(hits), dtype=np.int64, count=int(counts.sum()))]
    n_multi = 0
    if held.size:
        first = (np.cumsum(counts) - counts)[held]            # each held sample's run of hits in ids
        n_multi = int(np.count_nonzero(np.minimum.reduceat(ids, first) != np.maximum.reduceat(ids, first)))
    n_in = max(int(held.size), 1)
    m = n_multi / n_in
    S = math.pi * d * d / 4.0 * float(L.sum()) / float(np.prod(box))
    phi = S / (1.0 + m)
    err = phi * math.sqrt(max(m * (1 - m), 1.0 / n_in) / n_in)
    return float(phi), float(err), float(2.0 * m / (1.0 + m))


def _frame(u):
    """Two unit vectors perpendicular to u (and to each other)."""
    ref = np.array([0.0, 0.0, 1.0]) if abs(u[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    a = np.cross(u, ref)
    a /= np.linalg.norm(a)
    return a, np.cross(u, a)
