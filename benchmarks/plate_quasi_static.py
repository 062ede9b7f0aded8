"""The homogeneous PMB plate's K_IC from the implicit fracture solver against LEFM (docs/fracture.md).

The plate of docs/validation.md (a single layer of points, 500 x 500 um, centre crack 2a = 200 um,
a/W = 0.4, strips of 50 um, constants from E = 257 MPa and G0 = 0.0242 J/m^2 at each (dx, delta),
alpha = 0) loaded quasi-statically by pdnet.quasistatic.fracture (clamped strips) to the peak and a
little past it; K_IC = Eq. 24 at the peak stress against sqrt(E G0) = 2494 Pa m^0.5, at m = 4 for
delta/a = 0.4, 0.2, 0.1.

    .venv/bin/python benchmarks/plate_quasi_static.py [--finest 0.1]

The last line: ``plate quasi-static: K_IC / sqrt(E G0) at delta/a 0.4 A, 0.2 B, 0.1 C``.
"""
from __future__ import annotations

import argparse
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from validation_fracture import A_HALF, E_TARGET, G_TARGET, L, STRIP, slab_material  # noqa: E402

from pdnet import analysis as A  # noqa: E402
from pdnet import scenes  # noqa: E402
from pdnet.quasistatic import fracture  # noqa: E402


def plate(dx, delta):
    body = scenes.plate(L, L, dx, dx)
    body.cracks.append(scenes.centre_crack((L, L, dx), 2 * A_HALF, 90.0))
    scenes.add_strips(body, axis=1, width=STRIP)
    t0 = time.perf_counter()
    r = fracture(body, slab_material(delta, dx), area=L * dx, stop_fraction=0.5)
    wall = time.perf_counter() - t0
    K = A.k_i_centre_crack(r.peak[0], A_HALF, 0.5 * L)
    return {"dx": dx, "delta": delta, "points": body.n, "bonds": r.network.n_pairs, "events": r.extra["events"],
            "factorisations": r.factorisations, "peak": r.peak[0], "K": K,
            "ratio": K / A.lefm_toughness(E_TARGET, G_TARGET), "wall": wall, "energy_error": r.energy_error}


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--finest", type=float, default=0.1, help="the smallest delta/a (0.4, 0.2 or 0.1)")
    a = p.parse_args(argv)
    print(f"load average before: {os.getloadavg()[0]:.2f}")
    print("| dx [um] | delta [um] | delta/a | points | bonds | events to 0.5 peak | peak [MPa] | K_IC / sqrt(E G0) | energy balance | wall [s] |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    ratios = {}
    for d_over_a in (0.4, 0.2, 0.1):
        if d_over_a < a.finest - 1e-12:
            break
        delta = d_over_a * A_HALF
        r = plate(delta / 4, delta)
        ratios[d_over_a] = r["ratio"]
        print(f"| {r['dx'] * 1e6:.3g} | {delta * 1e6:.3g} | {d_over_a} | {r['points']} | {r['bonds']} | {r['events']} | "
              f"{r['peak'] / 1e6:.4f} | {r['ratio']:.3f} | {r['energy_error']:.1e} | {r['wall']:.0f} |", flush=True)
    print(f"load average after: {os.getloadavg()[0]:.2f}")
    print("plate quasi-static: K_IC / sqrt(E G0) at " + ", ".join(f"delta/a {k} {v:.3f}" for k, v in ratios.items()))


if __name__ == "__main__":
    main()
