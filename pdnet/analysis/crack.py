"""Crack paths from damage fields: damaged points, crack-tip tracking, the extension angle theta_0.

Conventions: the pre-crack is a segment p0-p1 in x-y (e.g. :func:`pdnet.scenes.centre_crack`); its
two tips are "tip 0" (at p0) and "tip 1" (at p1), and the outward direction of tip k points from the
crack centre to that tip. The pre-crack's bonds never exist, so damage is 0 everywhere at the start
and every damaged point marks bonds that broke during the run.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["crack_points", "crack_tips", "TipTrack", "track_tips", "extension_angle", "path_deviation"]


def _crack_frame(crack):
    p0 = np.asarray(crack.p0, dtype=float)
    p1 = np.asarray(crack.p1, dtype=float)
    c = 0.5 * (p0 + p1)
    d = (p1 - p0) / np.linalg.norm(p1 - p0)
    return p0, p1, c, d


def crack_points(positions, damage, threshold: float = 0.4, region=None) -> np.ndarray:
    """Indices of the points with damage above ``threshold`` (inside ``region`` if given).

    ``region``: ((xlo, ylo), (xhi, yhi)) [m] in reference x-y, e.g. the plate minus one horizon
    at the free edges, where the paper limits its crack analysis (surface effects).
    """
    if not 0.0 <= threshold < 1.0:
        raise ValueError(f"threshold must be in [0, 1), got {threshold!r}")
    x = np.asarray(positions, dtype=float)
    sel = np.asarray(damage) > threshold
    if region is not None:
        (xlo, ylo), (xhi, yhi) = region
        sel &= (x[:, 0] >= xlo) & (x[:, 0] <= xhi) & (x[:, 1] >= ylo) & (x[:, 1] <= yhi)
    return np.flatnonzero(sel)


def crack_tips(positions, damage, crack, threshold: float = 0.4, region=None) -> np.ndarray:
    """(2, 2) the current tip positions [m] (x, y) of the two crack branches.

    The tip of branch k is the damaged point (``damage > threshold``) on that tip's side of the
    crack centre (split by the line through the centre perpendicular to the crack) that lies
    farthest from the centre; a branch with no damaged point beyond its pre-crack tip keeps the
    pre-crack tip.
    """
    p0, p1, c, d = _crack_frame(crack)
    x = np.asarray(positions, dtype=float)[:, :2]
    idx = crack_points(positions, damage, threshold, region)
    tips = np.array([p0, p1])
    half = 0.5 * np.linalg.norm(p1 - p0)
    if idx.size == 0:
        return tips
    rel = x[idx] - c
    along = rel @ d
    dist = np.linalg.norm(rel, axis=1)
    for k, sign in ((0, -1.0), (1, 1.0)):
        side = sign * along > 0
        if np.any(side):
            j = int(np.argmax(np.where(side, dist, -np.inf)))
            if dist[j] > half:
                tips[k] = x[idx[j]]
    return tips


@dataclass(frozen=True)
class TipTrack:
    """Crack-tip positions over time: ``time`` (n,) [s], ``tips`` (n, 2, 2) [m] (time, branch, x-y)."""

    time: np.ndarray
    tips: np.ndarray

    def extension(self) -> np.ndarray:
        """(n, 2) distance of each tip from its pre-crack tip [m]."""
        return np.linalg.norm(self.tips - self.tips[0][None], axis=2)


def track_tips(positions, snapshots, times, crack, threshold: float = 0.4, region=None) -> TipTrack:
    """Tip positions for a sequence of damage snapshots ((n, N) array-like) at ``times`` [s].

    The first entry is the pre-crack tips (the tips at t = times[0] are taken from the snapshot).
    """
    _, p1, _, _ = _crack_frame(crack)
    tips = [crack_tips(positions, dmg, crack, threshold, region) for dmg in snapshots]
    return TipTrack(np.asarray(times, dtype=float), np.asarray(tips))


def extension_angle(positions, damage, crack, *, branch=None, threshold: float = 0.4,
                    r_min: float, r_max: float, region=None) -> float:
    """The crack extension angle theta_0 [degrees] between the new crack path and the pre-crack.

    For each branch the damaged points at distances ``r_min <= r <= r_max`` [m] from the pre-crack
    tip, lying ahead of it (``(x - tip) . d_out > -r_min``, d_out the outward crack direction), are
    fitted by a line through the tip (damage-weighted least squares of the direction); theta_0 is
    the angle from d_out to that line, in (-180, 180], positive counter-clockwise. With
    ``branch=None`` the mean of |theta_0| over the branches that have damaged points is returned
    (a centre crack's two branches are point-symmetric), with the sign of branch 1.

    ``r_min`` excludes the damage cloud that surrounds the tip itself (about one horizon);
    ``r_max`` stops before the free edges or the strips.
    """
    if not (0 <= r_min < r_max):
        raise ValueError(f"need 0 <= r_min < r_max, got r_min={r_min!r}, r_max={r_max!r} m")
    p0, p1, c, d = _crack_frame(crack)
    x = np.asarray(positions, dtype=float)[:, :2]
    dmg = np.asarray(damage, dtype=float)
    idx = crack_points(positions, damage, threshold, region)
    angles = {}
    for k, tip, dout in ((0, p0, -d), (1, p1, d)):
        rel = x[idx] - tip
        r = np.linalg.norm(rel, axis=1)
        sel = (r >= r_min) & (r <= r_max) & (rel @ dout > -r_min)
        if sel.sum() < 2:
            continue
        w = dmg[idx][sel]
        u = rel[sel]
        # direction through the tip: the principal axis of the weighted second moment about the tip
        m = (u * w[:, None]).T @ u
        vals, vecs = np.linalg.eigh(m)
        e = vecs[:, -1]
        if e @ (u * w[:, None]).sum(axis=0) < 0:
            e = -e
        ang = math.degrees(math.atan2(dout[0] * e[1] - dout[1] * e[0], dout @ e))
        angles[k] = ang
    if branch is not None:
        if branch not in (0, 1):
            raise ValueError(f"branch must be 0, 1 or None, got {branch!r}")
        if branch not in angles:
            raise ValueError(f"branch {branch}: fewer than 2 damaged points between r_min and r_max")
        return angles[branch]
    if not angles:
        raise ValueError("no branch has 2 damaged points between r_min and r_max: the crack has not grown")
    mag = float(np.mean([abs(a) for a in angles.values()]))
    sign = math.copysign(1.0, angles.get(1, angles.get(0)))
    return sign * mag


def path_deviation(positions, damage, crack, threshold: float = 0.4, region=None) -> float:
    """RMS distance [m] of the damaged points beyond the pre-crack tips from the pre-crack's line.

    0 for a crack that runs straight on along its own line; a measure of how far a crack path
    wanders (the paper's random network vs aligned, section 4.3). Only points whose projection
    on the crack direction lies beyond a tip count (the new crack, not the pre-crack flanks).
    Returns nan when there are none.
    """
    p0, p1, c, d = _crack_frame(crack)
    x = np.asarray(positions, dtype=float)[:, :2]
    idx = crack_points(positions, damage, threshold, region)
    rel = x[idx] - c
    along = rel @ d
    beyond = np.abs(along) > 0.5 * np.linalg.norm(p1 - p0)
    if not np.any(beyond):
        return float("nan")
    perp = rel[beyond] @ np.array([-d[1], d[0]])
    return float(np.sqrt(np.mean(perp**2)))
