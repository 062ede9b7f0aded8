"""Junctions: where two fibres' axes come within reach, and the bonds that join them there."""
from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from .fibre import _STRANDS


def _segment_distances(P, Q, i, j):
    """Closest distance of the segments P_i-Q_i and P_j-Q_j and the parameters (s, t) in [0, 1]."""
    d1 = Q[i] - P[i]
    d2 = Q[j] - P[j]
    r = P[i] - P[j]
    a = np.einsum("ij,ij->i", d1, d1)
    e = np.einsum("ij,ij->i", d2, d2)
    f = np.einsum("ij,ij->i", d2, r)
    c = np.einsum("ij,ij->i", d1, r)
    b = np.einsum("ij,ij->i", d1, d2)
    den = a * e - b * b
    s = np.where(den > 1e-12 * a * e, np.clip((b * f - c * e) / np.where(den > 0, den, 1), 0, 1), 0.0)
    t = (b * s + f) / e
    t_c = np.clip(t, 0, 1)
    s = np.where(t != t_c, np.clip((b * t_c - c) / a, 0, 1), s)
    t = t_c
    dist = np.linalg.norm(P[i] + s[:, None] * d1 - (P[j] + t[:, None] * d2), axis=1)
    return dist, s, t


def _crossings(P, Q, reach):
    """Pairs of fibres whose centre lines come within ``reach``: (i, j, s_i, t_j, distance)."""
    L = np.linalg.norm(Q - P, axis=1)
    mid = 0.5 * (P + Q)
    tree = cKDTree(mid)
    pairs = tree.query_pairs(0.5 * L.max() * 2 + reach, output_type="ndarray")
    if pairs.size == 0:
        return (np.zeros(0, np.int64),) * 2 + (np.zeros(0),) * 3
    i, j = pairs[:, 0], pairs[:, 1]
    near = np.linalg.norm(mid[i] - mid[j], axis=1) <= 0.5 * (L[i] + L[j]) + reach
    i, j = i[near], j[near]
    dist, s, t = _segment_distances(P, Q, i, j)
    keep = dist <= reach
    return i[keep], j[keep], s[keep], t[keep], dist[keep]


def _junction_pairs(first, nst, P, Q, ci, cj, si, tj, lattice):
    """Junction bonds: the 3 x 3 points of the two stations where fibres i and j come closest."""
    out = []
    for i, j, s, t in zip(ci, cj, si, tj):
        ki = min(int(s * nst[i]), nst[i] - 1)
        kj = min(int(t * nst[j]), nst[j] - 1)
        a = first[i] + _STRANDS * ki + np.arange(_STRANDS)
        b = first[j] + _STRANDS * kj + np.arange(_STRANDS)
        out.append(np.column_stack([np.repeat(a, _STRANDS), np.tile(b, _STRANDS)]))
    return np.concatenate(out) if out else np.zeros((0, 2), dtype=np.int64)
