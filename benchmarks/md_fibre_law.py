"""The MD fibre law (pdnet.fibre_law): one free fibre of the truss against the shipped MD curve, and
the step cost of the tabulated law against the PMB law on a fibre mat.

    python benchmarks/md_fibre_law.py [--fibre-only] [--figure docs/figures/md_fibre_law.png]

One free fibre (d = 0.2 um, h = d/8, L = 20 d, its middle section the weakest) pulled at 1/100 of
a wave transit per MD peak strain by the explicit engine; its nominal stress (grip force / A) against
the MD nominal curve (kg_pristine at the README's LJ scales) up to the MD peak; the energy the bonds
dissipate from the fibre's peak to its separation (from each bond's largest stretch,
:func:`pdnet.fibre_law.bond_dissipation`) against G0 A. The step cost: the quick random mat of
``pdnet paper`` (random2d, 100 x 100 x 5 um at d = 2.5 um), the same steps with the linear law and
with the MD law, timed in one run. The machine may be shared: the load average is printed before
and after, and the ratio is only as good as the machine was quiet.
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
MD = os.path.join(HERE, "..", "..", "shared", "md", "kg_pristine")
LJ = (0.5e-9, 4.0e-21, 1.66e-25)        # the README's LJ scales: sigma [m], epsilon [J], mass [kg]


def md_inputs():
    """(FibreParameters, FibreProperties, (strain, stress [Pa], band [Pa]), separation strain)."""
    import mdparams
    from pdnet.fibre_law import md_curve_si
    from pdnet.scenes.mats import FibreProperties
    p = mdparams.analyze(os.path.join(MD, "log.lammps"), os.path.join(MD, "dump.fibre.lammpstrj"), types=[1],
                         lj_scales=LJ)
    return p, FibreProperties.from_md(p), md_curve_si(p), float(p.strain_separation.value)


def free_fibre(fibre, curve, e_sep, *, d=0.2e-6, stations_per_d=8, slender=20, transits=100, chunk=200):
    """Pull one free fibre of the MD law to separation; returns a dict of its curve and energies."""
    from pdnet import Simulation
    from pdnet.boundary import Velocity
    from pdnet.fibre_law import bond_dissipation
    from pdnet.scenes.mats import single_fibre
    e, s, _ = curve
    h = d / stations_per_d
    L = slender * d
    m = single_fibre(L, fibre, diameter=d, spacing=h, grip_width=2.5 * h, curve=(e, s, e_sep))
    law = m.lattice.law
    body = m.body
    y = body.positions[:, 1]
    bot, top = body.group("bottom"), body.group("top")
    gauge = float(y[top].min() - y[bot].max())
    rate = law.strain_at_peak / (transits * L / fibre.wave_speed)
    speed = 0.5 * rate * gauge
    v0 = np.zeros_like(body.positions)
    yc = 0.5 * (y[top].min() + y[bot].max())
    v0[:, 1] = np.clip(rate * (y - yc), -speed, speed)
    sim = Simulation(body, m.material, [Velocity("bottom", (0, -speed, 0)), Velocity("top", (0, speed, 0))],
                     initial_velocity=v0, bonds=m.bonds)
    A = m.lattice.area
    strain, stress, diss = [0.0], [0.0], [0.0]
    peak, peak_diss = 0.0, 0.0
    t0 = time.perf_counter()
    while True:
        sim.run(steps=chunk)
        eps = 2.0 * speed * sim.time / gauge
        sig = 0.5 * (sim.reactions()[1, 1] - sim.reactions()[0, 1]) / A
        strain.append(eps)
        stress.append(sig)
        diss.append(bond_dissipation(sim))
        if sig > peak:
            peak, peak_diss = sig, diss[-1]
        # separated (a gap's strands broken) and well past it, or far beyond any separation
        if (sim.broken_bonds() >= 3 and eps > 1.3 * law.strain_at_peak) or eps > 0.5:
            break
    return {"strain": np.array(strain), "stress": np.array(stress), "dissipated": np.array(diss),
            "peak_dissipated": peak_diss, "area": A, "lattice": m.lattice, "law": law, "rate": rate,
            "steps": sim.step, "wall": time.perf_counter() - t0, "points": body.n, "broken": sim.broken_bonds()}


def curve_errors(run, curve):
    """(RMS error up to the MD peak / MD peak, peak error, strain-at-peak error, break energy error)."""
    e, s, _ = curve
    kp = int(np.argmax(s[e <= 0.5]))
    ep, sp = e[kp], s[kp]
    m = e <= ep
    pd = np.interp(e[m], run["strain"], run["stress"])
    rms = math.sqrt(float(np.mean((pd - s[m]) ** 2))) / sp
    k = int(np.argmax(run["stress"]))            # the sampled peak (every chunk of steps)
    peak, at = run["stress"][k], run["strain"][k]
    g = (run["dissipated"][-1] - run["peak_dissipated"]) / run["area"]
    return rms, peak / sp - 1.0, at / ep - 1.0, g / run["lattice"].fibre.G0 - 1.0, (ep, sp, peak, at, g)


def quick_mat(fibre, curve=None):
    from pdnet.scenes.mats import fibre_mat
    return fibre_mat((100e-6, 100e-6, 5e-6), fibre, diameter=2.5e-6, arrangement="random2d", phi=0.2, rng=1,
                     grip_width=5e-6, curve=curve)


def step_cost(fibre, curve, e_sep, steps=400):
    """Seconds per step of the same mat with the linear law and with the MD law (both warmed up)."""
    from pdnet import Simulation
    from pdnet.boundary import Velocity
    out = {}
    for name, c in (("linear", None), ("md", (curve[0], curve[1], e_sep))):
        m = quick_mat(fibre, c)
        sim = Simulation(m.body, m.material, [Velocity("bottom", (0, -0.1, 0)), Velocity("top", (0, 0.1, 0))],
                         bonds=m.bonds)
        sim.run(steps=20)                        # compile and warm
        t0 = time.perf_counter()
        sim.run(steps=steps)
        out[name] = (time.perf_counter() - t0) / steps
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--fibre-only", action="store_true", help="skip the step cost")
    ap.add_argument("--figure", default=None, help="write the MD curve against the PD fibre's (PNG)")
    args = ap.parse_args(argv)
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    p, fibre, curve, e_sep = md_inputs()
    run = free_fibre(fibre, curve, e_sep)
    rms, dpeak, dstrain, dg, (ep, sp, peak, at, g) = curve_errors(run, curve)
    law, lat = run["law"], run["lattice"]
    print(f"MD: E {fibre.E / 1e9:.4g} GPa, nominal peak {sp / 1e6:.4g} MPa at {ep:.4g}, G0 {fibre.G0:.4g} J/m^2, "
          f"separation at {e_sep:.4g}, strain rate {p.curve.strain_rate.value:.3g} 1/s")
    print(f"law: {len(law.law.strain)} nodes, meets the curve at {law.meet_strain:.4g}, softening length "
          f"{law.softening_length * 1e9:.3g} nm, h {lat.spacing * 1e9:.3g} nm, table break energy "
          f"{law.break_energy / fibre.G0:.4f} G0 (snap-back: {law.snapped})")
    print(f"free fibre: d {lat.diameter * 1e6:.3g} um, {run['points']} points, {run['steps']} steps, "
          f"{run['wall']:.1f} s, rate {run['rate']:.3g} 1/s, broken bonds {run['broken']}; peak "
          f"{peak / 1e6:.4g} MPa at {at:.4g}; break dissipation {g:.4g} J/m^2")
    if args.figure:
        figure(args.figure, run, curve, e_sep)
    cost = ""
    if not args.fibre_only:
        c = step_cost(fibre, curve, e_sep)
        print(f"step: linear {c['linear'] * 1e3:.3f} ms, md {c['md'] * 1e3:.3f} ms")
        cost = f", step cost {c['md'] / c['linear']:.3f} x PMB"
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print(f"md fibre law: curve err {100 * rms:.2f} % of peak, peak err {100 * dpeak:.2f} %, strain at peak err "
          f"{100 * dstrain:.2f} %, break energy err {100 * dg:.2f} %, cuts per broken fibre n/a (linear n/a)"
          f"{cost or ', step cost n/a x PMB'}")


def figure(path, run, curve, e_sep):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    e, s, b = curve
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, top in zip(axes, (0.15, e_sep * 1.05)):
        m = e <= top
        ax.fill_between(e[m], (s[m] - 2 * b[m]) / 1e6, (s[m] + 2 * b[m]) / 1e6, color="0.8", label="MD +- 2 s.e.")
        ax.plot(e[m], s[m] / 1e6, "k-", lw=1, label="MD (kg_pristine), nominal")
        law = run["law"]
        ls = np.asarray(law.law.strain)
        k = ls <= top
        ax.plot(ls[k], np.asarray(law.law.phi)[k] * law.E / 1e6, "b--", lw=1, label="bond law phi(s) E")
        ax.plot(run["strain"], run["stress"] / 1e6, "r-", lw=1.2, label="PD free fibre (grip force / A)")
        ax.set_xlim(0, top)
        ax.set_xlabel("engineering strain [-]")
        ax.set_ylabel("nominal stress [MPa]")
    axes[0].set_title("to the peak")
    axes[1].set_title("to separation (bond law: one gap's stretch)")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


if __name__ == "__main__":
    sys.exit(main())
