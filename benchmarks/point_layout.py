"""Point-array layout of the bond loop at 1e6 points: separate arrays against one 64-byte record per point.

The engine's row loop gathers, for each partner j, x[j] (3 doubles), x0[j] (3), vol[j] and s0[j]:
four arrays, so at 1e6 points (48 MB of positions, beyond the caches) a row sweep over a grid body
follows 4 x (2m + 1) rows of memory at once. This benchmark times the same PMB row loop (force and
minimum stretch, no breaking) over the same bonds of an n x n plate (m = 3, x fastest) with the
point data in the engine's separate arrays and packed as one record of 8 doubles per point
(x, y, z, x0, y0, z0, vol, s0: one cache line), one thread, best of ``--repeat``, and checks that
both give the same forces. Prints the directed bond updates/s of each and the ratio.

Usage: NUMBA_NUM_THREADS=1 python benchmarks/point_layout.py [--side 1000] [--repeat 5]
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path

import numpy as np
from numba import njit, prange

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


@njit(parallel=True, fastmath={"reassoc", "nsz"}, cache=True)
def rows_separate(x, x0, vol, s0, indptr, indices, c, f, smin):
    for i in prange(x.shape[0]):
        fx = 0.0
        fy = 0.0
        fz = 0.0
        m = np.inf
        for k in range(indptr[i], indptr[i + 1]):
            j = indices[k]
            dx = x[i, 0] - x[j, 0]
            dy = x[i, 1] - x[j, 1]
            dz = x[i, 2] - x[j, 2]
            ex = x0[i, 0] - x0[j, 0]
            ey = x0[i, 1] - x0[j, 1]
            ez = x0[i, 2] - x0[j, 2]
            r = math.sqrt(dx * dx + dy * dy + dz * dz)
            r0 = math.sqrt(ex * ex + ey * ey + ez * ez)
            s = (r - r0) / r0
            g = -(c * vol[j] * s * (1.0 if s < s0[j] else 0.0)) / r
            fx += dx * g
            fy += dy * g
            fz += dz * g
            m = min(m, s)
        f[i, 0] = fx
        f[i, 1] = fy
        f[i, 2] = fz
        smin[i] = m


@njit(parallel=True, fastmath={"reassoc", "nsz"}, cache=True)
def rows_packed(p, indptr, indices, c, f, smin):
    for i in prange(p.shape[0]):
        fx = 0.0
        fy = 0.0
        fz = 0.0
        m = np.inf
        for k in range(indptr[i], indptr[i + 1]):
            j = indices[k]
            dx = p[i, 0] - p[j, 0]
            dy = p[i, 1] - p[j, 1]
            dz = p[i, 2] - p[j, 2]
            ex = p[i, 3] - p[j, 3]
            ey = p[i, 4] - p[j, 4]
            ez = p[i, 5] - p[j, 5]
            r = math.sqrt(dx * dx + dy * dy + dz * dz)
            r0 = math.sqrt(ex * ex + ey * ey + ez * ez)
            s = (r - r0) / r0
            g = -(c * p[j, 6] * s * (1.0 if s < p[j, 7] else 0.0)) / r
            fx += dx * g
            fy += dy * g
            fz += dz * g
            m = min(m, s)
        f[i, 0] = fx
        f[i, 1] = fy
        f[i, 2] = fz
        smin[i] = m


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--side", type=int, default=1000, help="points per side of the plate (default 1000: 1e6)")
    ap.add_argument("--repeat", type=int, default=5)
    a = ap.parse_args(argv)
    from pdnet.bonds import find_bonds
    print(f"load average before: {os.getloadavg()}")
    n = a.side
    g = np.arange(n, dtype=float)
    X, Y = np.meshgrid(g, g)                            # x fastest
    x0 = np.column_stack([X.ravel(), Y.ravel(), np.zeros(n * n)])
    bonds = find_bonds(x0, 3.0)
    indptr, indices = bonds.indptr, bonds.indices
    rng = np.random.default_rng(1)
    x = x0 + 1e-3 * rng.standard_normal(x0.shape)
    vol = np.ones(n * n)
    s0 = np.full(n * n, 1.0)
    p = np.ascontiguousarray(np.column_stack([x, x0, vol, s0]))
    f1, f2 = np.zeros_like(x), np.zeros_like(x)
    m1, m2 = np.zeros(n * n), np.zeros(n * n)
    rows_separate(x, x0, vol, s0, indptr, indices, 1.0, f1, m1)
    rows_packed(p, indptr, indices, 1.0, f2, m2)
    assert np.abs(f1 - f2).max() <= 1e-12 * np.abs(f1).max() and np.array_equal(m1, m2)
    best = {"separate": np.inf, "packed": np.inf}
    for _ in range(a.repeat):
        t = time.perf_counter()
        rows_separate(x, x0, vol, s0, indptr, indices, 1.0, f1, m1)
        best["separate"] = min(best["separate"], time.perf_counter() - t)
        t = time.perf_counter()
        rows_packed(p, indptr, indices, 1.0, f2, m2)
        best["packed"] = min(best["packed"], time.perf_counter() - t)
    b = indices.shape[0]
    print(f"{n * n} points, {b} directed bonds ({b / (n * n):.1f} per point)")
    for k, t in best.items():
        print(f"  {k:9s}: {t * 1e3:8.1f} ms per pass, {b / t:.3g} directed bond updates/s")
    print(f"load average after: {os.getloadavg()}")
    print(f"ratio packed / separate: {best['separate'] / best['packed']:.3f}")


if __name__ == "__main__":
    main()
