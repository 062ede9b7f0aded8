"""Step time of a fibre mat (300 x 300 x 5 um, d = 2 um) and the paper-size random network, reorder="morton" vs None.

One thread (run it with NUMBA_NUM_THREADS=1), the two simulations alternating, best of 5; prints the load average before/after.
Usage: NUMBA_NUM_THREADS=1 python benchmarks/reorder_scenes.py
"""
import os, time, sys
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import pdnet
from pdnet import scenes
from pdnet.scenes.mats import FibreProperties, fibre_mat
from pdnet.solver import Simulation, Velocity
f = FibreProperties(E=1.143e9, strength=53.96e6, G0=0.304)
print("load before", os.getloadavg())
def mat_sim(order):
    m = fibre_mat((300e-6, 300e-6, 5e-6), f, diameter=2e-6, arrangement="random2d", rng=1, grip_width=10e-6)
    return Simulation(m.body, m.material, [Velocity("bottom", (0, -1.0, 0)), Velocity("top", (0, 1.0, 0))],
                      bonds=m.bonds, reorder=order)
def net_sim(order):
    body, _ = scenes.random_network((500e-6, 500e-6, 5e-6), 150, 5e-6, rng=1)
    scenes.add_strips(body, 1, 50e-6)
    mat = pdnet.PMB(0.6819e27, 20e-6, 0.00148, alpha=0.25, density=1250.0)
    return Simulation(body, mat, [Velocity("bottom", (0, -1.0, 0)), Velocity("top", (0, 1.0, 0))], reorder=order)
for name, make, steps in (("mat 300 um", mat_sim, 200), ("network 500 um delta 20", net_sim, 50)):
    sims = {o: make(o) for o in ("morton", None)}
    for s in sims.values():
        s.run(steps=5, every=5)
    best = {o: 1e9 for o in sims}
    for _ in range(5):
        for o, s in sims.items():
            t = time.perf_counter(); s.run(steps=steps, every=steps); best[o] = min(best[o], (time.perf_counter() - t) / steps)
    s = sims[None]
    print(f"{name}: {s.body.n} points, {s.bonds.n_directed} directed bonds: morton {best['morton']*1e3:.3f} ms/step, "
          f"None {best[None]*1e3:.3f} ms/step, ratio None/morton {best[None]/best['morton']:.3f}")
print("load after", os.getloadavg())
