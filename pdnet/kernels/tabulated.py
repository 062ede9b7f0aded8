"""Tabulated bond laws (:class:`pdnet.law.Tabulated`): the law's phi from its nodes, with each bond's
largest stretch as its history, and the row loops of a body that has such a law.
"""
from __future__ import annotations

import math

import numpy as np
from numba import literally, njit

from .._target import vector_width
from .bondlaw import _BREAK_MARGIN, _pmb_rk, reference_length
from .rows import _u

# ---- tabulated bond laws (pdnet.law.Tabulated): a row loop of their own ---------------------------
# A body with a tabulated family carries, per bond code (row of ctab), the law's kind and its nodes
# (``LawArrays``: ``kind`` (R+1,) int64, ``ptr`` (R+2,) int64 into ``xs``/``ys``, the nodes' stretch and
# phi), and per directed bond the largest stretch so far, ``smax`` (B,) float64 (the irreversibility;
# each copy of a bond is written by its own row only, so no two threads touch one entry). The PMB
# rows above never see these arrays: a body without a tabulated family runs exactly as before.
LAW_BRITTLE, LAW_DAMAGE, LAW_PLASTIC = 0, 1, 2


@njit(inline="always")
def _law_envelope(t, a, e, xs, ys, hint):
    """phi on the envelope of the nodes ``xs[a:e]``, ``ys[a:e]`` at stretch t (compression along the
    first segment's slope; 0 past the last node), the first segment's slope, and the segment: its
    first node relative to a (the last node at or below t short of the last; -1 off the table).

    ``hint`` (relative to a; 0 when none): the segment of the bond's largest stretch. A bond's
    stretch moves little in a step, so its segment is the hint's or the next in nearly every call:
    the search looks at those two, then bisects the rest (the same segment as bisection over all
    nodes; a loaded fibre mat's tables of 551 nodes took 0.64 ms of a 1.34 ms row sweep by
    bisection alone, benchmarks/md_fibre_law.py)."""
    k0 = ys[a + 1] / xs[a + 1]
    if t < 0.0:
        return k0 * t, k0, -1
    if t > xs[e - 1]:
        return 0.0, k0, -1
    lo = a + hint
    lo = a if (lo < a or lo > e - 2 or xs[lo] > t) else lo
    hi = e - 1
    if xs[lo + 1] > t:
        hi = lo + 1
    elif lo + 2 < e - 1 and xs[lo + 2] > t:
        lo += 1
        hi = lo + 1
    while hi - lo > 1:                       # xs[lo] <= t <= xs[hi]
        mid = (lo + hi) >> 1
        if xs[mid] <= t:
            lo = mid
        else:
            hi = mid
    w = (t - xs[lo]) / (xs[hi] - xs[lo])
    return ys[lo] + w * (ys[hi] - ys[lo]), k0, lo - a


@njit(inline="always")
def law_phi(kind, a, e, xs, ys, s, sm, hint):
    """(phi, segment) of a bond of law ``kind`` (nodes ``a:e``) at stretch s with largest stretch so
    far sm >= 0 (:class:`pdnet.law.Tabulated`: the envelope when loading further, else the damage
    secant or the plastic line of the initial slope); ``kind`` LAW_BRITTLE: phi = s. ``hint``: the
    segment of sm (:func:`_law_envelope`; 0 when not known); the segment returned is that of s when
    s >= sm (the new largest stretch's), else the hint."""
    if kind == LAW_BRITTLE:
        return s, hint
    if s >= sm:
        phi, _, seg = _law_envelope(s, a, e, xs, ys, hint)
        return phi, seg
    env, k0, _ = _law_envelope(sm, a, e, xs, ys, hint)
    if kind == LAW_DAMAGE:
        if s < 0.0 or sm <= 0.0:
            return k0 * s, hint
        return env * s / sm, hint
    return env - k0 * (sm - s), hint


@njit(inline="always")
def _law_bond(i, j, k, x, x0, vol, code, ctab, rtab, lengths):
    """(b, delx, dely, delz, r, r0, c V_j, stretch) of directed bond k = i-j of a tabulated row;
    ``lengths`` (a constant of the caller): r0 and c V_j from the bond table ``rtab``."""
    b = code[k]
    delx = x[i, 0] - x[j, 0]
    dely = x[i, 1] - x[j, 1]
    delz = x[i, 2] - x[j, 2]
    r = math.sqrt(delx * delx + dely * dely + delz * delz)
    if lengths:
        r0 = rtab[b, 0]
        cvj = rtab[b, 1]
    else:
        r0 = reference_length(x0[i, 0] - x0[j, 0], x0[i, 1] - x0[j, 1], x0[i, 2] - x0[j, 2])
        cvj = ctab[b] * vol[j]
    return b, delx, dely, delz, r, r0, cvj, (r - r0) / r0


def _law_row_loops(length_table: bool):
    """The two row loops of a tabulated body, for one source of the bonds' lengths (a constant of the
    generated kernels, as ``length_table`` of :func:`_row_loop`: with the bond table chosen at run
    time inside the loop, the first pass ran 1.5x slower on a fibre mat, one thread).

    On a law's first segment every law is linear, loading and unloading alike (``phi = k0 s``, the
    damage secant and the plastic line are that segment), so no history is needed there: a bond's
    largest stretch in ``smax`` (indexed by the bond's full index: ``slot[k]`` for compacted rows)
    stays 0 until its stretch passes the first node (``lx[b]``, ``ly[b]``: the segment's end and
    slope per code; inf and 1, phi = s, for a brittle code).

    ``linear(i, k0, k1, x, x0, vol, indices, code, ctab, stab, rtab, s0i, lx, ly, horizon, half_lc,
    nu_slope, nu_offset, bits)`` -> ``(fx, fy, fz, intact bonds, break candidates, bonds past the first
    segment)``: the row of a point none of whose bonds has a history, every bond on its first
    segment (read-only and without branches, as the PMB rows; within 2 % of the PMB row's time on a
    fibre mat). A row with a bond past its first segment is to be done again by ``full``.

    ``full(i, k0, k1, x, x0, vol, indices, code, ctab, stab, rtab, s0i, lkind, lptr, lx, ly, smax, slot,
    horizon, half_lc, nu_slope, nu_offset)`` -> the same: each bond's phi from its largest stretch
    (:func:`law_phi`; ``k0 s`` on the first segment, the same operations as ``linear``), each one's
    largest stretch kept in ``smax`` (each copy of a bond is written by its own row only). Two
    functions, not one loop with a branch: with the table's search inside the row loop, even where
    it never ran, the rows of a fibre mat on their first segments took 2.5-3x the PMB row's time."""
    lengths = length_table

    @njit(fastmath={"reassoc", "nsz"}, error_model="numpy", cache=True)
    def linear(i, k0, k1, x, x0, vol, indices, code, ctab, stab, rtab, s0i, lx, ly, horizon, half_lc,
               nu_slope, nu_offset, bits):
        vector_width(literally(bits))
        fx = 0.0
        fy = 0.0
        fz = 0.0
        nalive = 0
        ncand = 0
        nlaw = 0
        for kk in range(k0, k1):
            k = _u(kk)
            j = _u(indices[k])
            b, delx, dely, delz, r, r0, cvj, stretch = _law_bond(i, j, k, x, x0, vol, code, ctab, rtab, lengths)
            intact = b != 0
            on_first = stretch <= lx[b]
            rk = _pmb_rk(ly[b] * stretch, r0, cvj, horizon, half_lc, nu_slope, nu_offset, 1.0)
            # (``and``, not ``&``: with ``&`` of these booleans the loop ran 1.6x slower, one thread)
            fbond = -(rk / r) if (intact and on_first and r > 0.0) else 0.0
            fx += delx * fbond
            fy += dely * fbond
            fz += delz * fbond
            sb = stab[b]
            lim = sb if sb < s0i else s0i
            ncand += 1 if (intact and stretch > lim - _BREAK_MARGIN) else 0
            nalive += 1 if intact else 0
            nlaw += 1 if (intact and not on_first) else 0
        return fx, fy, fz, nalive, ncand, nlaw

    @njit(fastmath={"reassoc", "nsz"}, error_model="numpy", cache=True)
    def full(i, k0, k1, x, x0, vol, indices, code, ctab, stab, rtab, s0i, lkind, lptr, lx, ly, smax, sseg, slot,
             horizon, half_lc, nu_slope, nu_offset):
        slotted = slot.shape[0] > 0
        fx = 0.0
        fy = 0.0
        fz = 0.0
        nalive = 0
        ncand = 0
        nlaw = 0
        for kk in range(k0, k1):
            k = _u(kk)
            j = _u(indices[k])
            b, delx, dely, delz, r, r0, cvj, stretch = _law_bond(i, j, k, x, x0, vol, code, ctab, rtab, lengths)
            if b == 0:
                continue
            nalive += 1
            sb = stab[b]
            lim = sb if sb < s0i else s0i
            ncand += 1 if stretch > lim - _BREAK_MARGIN else 0
            kf = _u(slot[k]) if slotted else k
            sm = smax[kf]
            x1 = lx[b]
            if stretch <= x1 and sm <= x1:
                phi = ly[b] * stretch                # on the first segment (every bond of a brittle code)
            else:
                phi, seg = law_phi(lkind[b], lptr[b], lptr[b + 1], lx, ly, stretch, sm, sseg[kf])
                if stretch > sm:
                    smax[kf] = stretch
                    sseg[kf] = seg if seg >= 0 else 0
                nlaw += 1
            rk = _pmb_rk(phi, r0, cvj, horizon, half_lc, nu_slope, nu_offset, 1.0)
            fbond = -(rk / r) if r > 0.0 else 0.0
            fx += delx * fbond
            fy += dely * fbond
            fz += delz * fbond
        return fx, fy, fz, nalive, ncand, nlaw
    return linear, full


# the reference lengths from the positions, and from the bond table (pdnet.bondtable)
_row_forces_law_linear, _row_forces_law = _law_row_loops(length_table=False)
_row_forces_law_linear_r, _row_forces_law_r = _law_row_loops(length_table=True)


@njit(inline="always")
def _law_row(i, k0, k1, x, x0, vol, indices, code, ctab, stab, rtab, s0i, lkind, lptr, lx, ly, smax, sseg, hist,
             slot, horizon, half_lc, nu_slope, nu_offset, bits):
    """A tabulated row (float64, constant s0): (fx, fy, fz, intact bonds, break candidates), by
    :func:`_law_row_loops`' ``linear`` loop where row i has no history (``hist[i] == 0``) and stays
    on the first segments, else by its ``full`` loop; the bond table's variant when the body has one
    (``rtab``).

    ``hist[i]`` (uint8 per point, zeros at set-up, when no bond has a history) is 1 while row i holds
    an intact bond off its first segment (its largest stretch is kept past it from then on); the row
    writes its own flag. The flag is a function of the run's history, so a run gives the same bits
    from any number of threads; the two loops sum a row's bonds in different orders (round-off)."""
    if rtab.shape[0] > 0:
        if hist[i] == 0:
            fx, fy, fz, nalive, ncand, nlaw = _row_forces_law_linear_r(i, k0, k1, x, x0, vol, indices, code, ctab,
                                                                       stab, rtab, s0i, lx, ly, horizon, half_lc,
                                                                       nu_slope, nu_offset, bits)
            if nlaw == 0:
                return fx, fy, fz, nalive, ncand
        fx, fy, fz, nalive, ncand, nlaw = _row_forces_law_r(i, k0, k1, x, x0, vol, indices, code, ctab, stab, rtab,
                                                            s0i, lkind, lptr, lx, ly, smax, sseg, slot, horizon, half_lc,
                                                            nu_slope, nu_offset)
    else:
        if hist[i] == 0:
            fx, fy, fz, nalive, ncand, nlaw = _row_forces_law_linear(i, k0, k1, x, x0, vol, indices, code, ctab,
                                                                     stab, rtab, s0i, lx, ly, horizon, half_lc,
                                                                     nu_slope, nu_offset, bits)
            if nlaw == 0:
                return fx, fy, fz, nalive, ncand
        fx, fy, fz, nalive, ncand, nlaw = _row_forces_law(i, k0, k1, x, x0, vol, indices, code, ctab, stab, rtab,
                                                          s0i, lkind, lptr, lx, ly, smax, sseg, slot, horizon, half_lc,
                                                          nu_slope, nu_offset)
    hist[i] = 1 if nlaw > 0 else 0
    return fx, fy, fz, nalive, ncand


NO_LAW = (np.zeros(0, dtype=np.int64), np.zeros(1, dtype=np.int64), np.zeros(0), np.zeros(0), np.zeros(0),
          np.zeros(0, dtype=np.int32), np.zeros(0, dtype=np.uint8))
