"""The points' order inside a Simulation: bond loop throughput with reorder=None against "morton".

Scene: the plate of ``benchmarks/scale.py`` (one 5 um layer on a 5 um grid, built by
``pdnet.scenes.block`` in grid order, x fastest; m = delta/dx = 3, 28 neighbours per point;
s00 = 1 so that no bond breaks while timing; native mode, default dt), square, at each
``--points``. ``--layout shuffled``: the same plate with its points in a random order (seed 0; the
order of an unordered point cloud, the worst case of fibre-by-fibre mats); ``--layout cube``: a
cube on the same grid, grid order (m = 3, 122 neighbours per point). For each size both
simulations are built in this process, warmed, then timed in turn (None, morton, None, morton,
...; ``--repeat`` rounds, best of each), on the Numba threads the environment gives
(``NUMBA_NUM_THREADS=1`` for the per-core figure).

Throughput = directed bonds x steps / time of ``sim.run(observers=[])`` (the loop only), from the process's CPU
time (with one thread the cost of the work itself, less disturbed by other jobs on a shared
machine than the wall time) and from the wall time. The ratio morton / None is the figure to
quote; the load average is printed before and after.

Usage: NUMBA_NUM_THREADS=1 python benchmarks/reorder.py [--points 1e5,1e6,2e6] [--repeat 3]
       [--layout grid|shuffled|cube] [--tile 32]
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

UM = 1e-6


def build(npts: float, reorder, layout: str = "grid"):
    import numpy as np
    import pdnet
    from pdnet import scenes
    dx = 5 * UM
    if layout == "cube":
        side = int(round(npts ** (1 / 3)))
        body = scenes.block((side * dx, side * dx, side * dx), dx)
    else:
        side = int(round(math.sqrt(npts)))
        body = scenes.block((side * dx, side * dx, dx), dx)
    if layout == "shuffled":
        perm = np.random.default_rng(0).permutation(body.n)
        body = pdnet.Body(body.positions[perm], body.volumes[perm], lattice_constant=dx)
    strip = min(25 * UM, 0.2 * side * dx)
    scenes.add_strips(body, 1, strip)
    mat = pdnet.PMB(0.6819e27, 3 * dx, 1.0, alpha=0.25, density=1250.0)
    v0 = scenes.linear_profile(body, 1, 1.0, strip)
    return pdnet.Simulation(body, mat, [pdnet.Velocity("bottom", (0, -1.0, 0)), pdnet.Velocity("top", (0, 1.0, 0))],
                            initial_velocity=v0, reorder=reorder)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--points", default="1e5,1e6,2e6", help="comma-separated plate sizes (points)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--tile", type=int, default=None,
                    help="cells per tile edge of the Z-order (pdnet.ordering.TILE; 1: plain Z-order of cells)")
    ap.add_argument("--layout", choices=("grid", "shuffled", "cube"), default="grid",
                    help="the body's own order: the plate as built, shuffled, or a cube")
    ap.add_argument("--target", type=float, default=1.0, help="seconds per timing at 1e8 updates/s")
    args = ap.parse_args(argv)
    import numba
    import numpy as np
    import pdnet.ordering
    if args.tile is not None:
        pdnet.ordering.TILE = args.tile
    print(f"load average before {os.getloadavg()}, {numba.get_num_threads()} Numba thread(s), "
          f"layout {args.layout}, tile {pdnet.ordering.TILE}", flush=True)
    for npts in (float(p) for p in args.points.split(",")):
        t0 = time.perf_counter()
        sims = {r: build(npts, r, args.layout) for r in (None, "morton")}
        setup = {r: s.neighbour_time for r, s in sims.items()}
        build_s = time.perf_counter() - t0
        nb = sims[None].bonds.n_directed
        assert sims["morton"].bonds.n_directed == nb
        for s in sims.values():
            s.run(steps=2, every=2)                          # warm: compiles / loads the kernels
        steps = max(3, int(args.target * 1e8 / nb))
        cpu = {r: math.inf for r in sims}
        wall = {r: math.inf for r in sims}
        for _ in range(args.repeat):
            for r, s in sims.items():
                t1, c1 = time.perf_counter(), time.process_time()
                s.run(steps=steps, observers=[])         # the step loop alone: no output
                wall[r] = min(wall[r], time.perf_counter() - t1)
                cpu[r] = min(cpu[r], time.process_time() - c1)
        # the same motion whatever the order (round-off of the force sums' order only)
        p0, p1 = sims[None].positions, sims["morton"].positions
        dev = float(np.abs(p0 - p1).max() / np.abs(p0).max())
        rate = {r: (nb * steps / cpu[r], nb * steps / wall[r]) for r in sims}
        print(f"{sims[None].body.n:8d} points {nb:10d} directed bonds, {steps} steps x {args.repeat}: "
              f"None {rate[None][0]:.3g} upd/s CPU ({rate[None][1]:.3g} wall), "
              f"morton {rate['morton'][0]:.3g} CPU ({rate['morton'][1]:.3g} wall); "
              f"ratio morton/None {rate['morton'][0] / rate[None][0]:.2f} CPU, "
              f"{rate['morton'][1] / rate[None][1]:.2f} wall; positions differ by {dev:.1e} relative; "
              f"build {build_s:.1f} s (neighbour list {setup[None]:.1f} s)", flush=True)
        del sims
    print(f"load average after {os.getloadavg()}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
