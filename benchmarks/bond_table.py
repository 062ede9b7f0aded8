"""The bond table's length column and the vector width: the step loop with and without each, ratio in one run.

Scenes: the plate of benchmarks/throughput.py (10 000 points, delta = 12 dx, 3.9 M directed bonds,
58 distinct bond lengths) and, with ``--big``, the 1e6-point plate of benchmarks/halfbonds.py
(delta = 3 dx, 28 M directed bonds, 6 lengths) and, with ``--mat``, a fibre-model mat (random2d,
300 x 300 x 5 um, d = 2 um fibres, 8-9 bonds per point, whose many bond lengths leave it without
a table: both of its simulations recompute, and only the vector width is compared). For each
scene, in one subprocess per vector width (``PDNET_VECTOR_WIDTH``, which sets the step loop's
width, pdnet/_target.py; by default a simulation picks 512 bits from 40 bonds per point on
AVX-512 CPUs, else 256), two simulations of the same scene, ``length_table=False`` (each reference
length recomputed from both ends) and the default (lengths from the table), run
``sim.run(steps, observers=[])`` alternately, each timing from the same state (20 steps in), until
the best time of each is stable; 1 Numba thread unless ``--threads``. Prints directed bond
updates/s and the ratios (table / recomputed; 512 / 256 bits), and the load average before and
after: on a shared machine only the ratios mean something.

Usage: python benchmarks/bond_table.py [--big] [--mat] [--steps 50] [--threads 1]
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))


def mat_simulation(length_table=None):
    """The fibre-model mat of benchmarks/reorder_scenes.py (random2d, 300 x 300 x 5 um, d = 2 um), pulled at +-1 m/s."""
    from pdnet.scenes.mats import FibreProperties, fibre_mat
    from pdnet.solver import Simulation, Velocity
    mat = fibre_mat((300e-6, 300e-6, 5e-6), FibreProperties(E=1.143e9, strength=53.96e6, G0=0.304), diameter=2e-6,
                    arrangement="random2d", rng=1, grip_width=10e-6)
    return Simulation(mat.body, mat.material, [Velocity("bottom", (0, -1.0, 0)), Velocity("top", (0, 1.0, 0))],
                      bonds=mat.bonds, length_table=length_table)


def measure(scene: str, steps: int) -> None:
    """In this process: best seconds per step of the two simulations; prints a RESULT line."""
    import numpy as np
    from benchmarks.halfbonds import big_plate_simulation
    from benchmarks.throughput import plate_simulation

    make = {"plate": plate_simulation, "big": big_plate_simulation, "mat": mat_simulation}[scene]
    sims = {}
    start = {}
    for name, lt in (("recomputed", False), ("table", None)):
        sim = make(length_table=lt)
        sim.run(steps=20, observers=[])         # deformed, warm
        sims[name] = sim
        start[name] = sim.get_state()           # every timing starts here
    assert sims["recomputed"].bond_table is None
    assert (sims["table"].bond_table is None) == (scene == "mat")
    best = {k: np.inf for k in sims}
    stable = 0
    for r in range(30):
        old = dict(best)
        for name, sim in sims.items():
            sim.set_state(start[name])
            t0 = time.perf_counter()
            sim.run(steps=steps, observers=[])
            best[name] = min(best[name], (time.perf_counter() - t0) / steps)
        stable = stable + 1 if all(best[k] > 0.98 * old[k] for k in best) else 0
        if stable >= 3 and r >= 5:
            break
    b = sims["table"].bonds.n_directed
    table = sims["table"].bond_table
    assert sims["table"].vector_width == sims["recomputed"].vector_width
    print(f"RESULT {scene} width={sims['table'].vector_width} rows={table.n_rows if table else 0} "
          f"recomputed {b / best['recomputed']:.4g} table {b / best['table']:.4g} updates/s "
          f"ratio {best['recomputed'] / best['table']:.3f}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--big", action="store_true", help="also the 1e6-point plate")
    ap.add_argument("--mat", action="store_true", help="also a fibre-model mat (vector width only)")
    ap.add_argument("--steps", type=int, default=50, help="steps per timing")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--_measure", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args._measure:
        measure(args._measure, args.steps)
        return
    print(f"load average before: {os.getloadavg()}")
    rates = {}
    for scene in ("plate",) + (("big",) if args.big else ()) + (("mat",) if args.mat else ()):
        for width in ("512", "256"):
            env = dict(os.environ, NUMBA_NUM_THREADS=str(args.threads))
            env.pop("NUMBA_CPU_FEATURES", None)
            env["PDNET_VECTOR_WIDTH"] = width
            steps = {"plate": args.steps, "big": max(2, args.steps // 10), "mat": 4 * args.steps}[scene]
            out = subprocess.run([sys.executable, __file__, "--_measure", scene, "--steps", str(steps)],
                                 env=env, capture_output=True, text=True)
            if out.returncode:
                print(out.stderr[-2000:])
                raise SystemExit(f"{scene}, {width} bits failed")
            line = [ln for ln in out.stdout.splitlines() if ln.startswith("RESULT")][-1]
            print(line)
            f = line.split()
            rates[scene, f[2]] = (float(f[5]), float(f[7]))
        w512, w256 = rates[scene, "width=512"], rates[scene, "width=256"]
        print(f"{scene}: 512 / 256 bits: recomputed {w512[0] / w256[0]:.3f}, table {w512[1] / w256[1]:.3f}; "
              f"table 512 bits / recomputed 256 bits {w512[1] / w256[0]:.3f}")
    print(f"load average after: {os.getloadavg()}")


if __name__ == "__main__":
    main()
