"""The MD fibre law (pdnet.fibre_law): one free fibre of the truss against the shipped MD curve, the
energy of one break, the step cost of the tabulated law against the PMB law on a fibre mat, and the
cuts per broken fibre of a mat pulled dynamically with each law.

    python benchmarks/md_fibre_law.py [--fibre-only] [--no-mats] [--figure docs/figures/md_fibre_law.png]
    python benchmarks/md_fibre_law.py --mats-only [--mats-figure docs/figures/md_law_mats.png]

* The curve: one free fibre (d = 0.2 um, h = d/8, L = 20 d, its middle section the weakest) pulled by
  the quasi-static solver (pdnet.quasistatic.fracture, sliding grips) past its peak; its nominal
  stress (grip force / A) against the MD nominal curve (kg_pristine at the README's LJ scales), its
  strain mapped to the MD's L0 by the law's rest length. RMS error on the MD grid up to the lower
  of the two peaks' strains, over the MD peak; the peak and its strain.
* The break energy: a fibre of 10 stations (0.25 um, shorter than the 0.27 um over which the
  fibre's stored energy at the peak would exceed G0 A and snap back) pulled by the explicit engine
  at 1e6 /s to separation; what its bonds dissipate from the peak on
  (:func:`pdnet.fibre_law.bond_dissipation`, from each bond's largest stretch) against G0 A; and the
  table's break energy over the station spacing.
* The step cost: the quick random mat of ``pdnet paper`` (random2d, 100 x 100 x 5 um at d = 2.5 um),
  the same steps with the linear law and with the MD law alternated in one process until the ratio
  is stable; at rest (every bond on its law's first segment) and stretched by 1.5 % (a quarter of
  the MD law's bonds past it: their rows look their phi up in the table). The load average is printed before and after: the ratio is as good as the machine was quiet.
* The cuts per broken fibre: the same mat pulled at the pipeline's rate with each law
  (pdnet.paper.fibres.breaks_per_fibre at the end of the run).
* ``--mats-only``: the quick random mat, intact and with the paper's centre crack (a/W = 0.4), seeds
  1-3, pulled quasi-statically (pdnet.protocols.fracture_mat) until the force falls below
  ``--stop-fraction`` (0.05) of its peak with each law, the MD law's saw-tooth thinned to
  ``--max-teeth`` (32) teeth (with every kink's, a tooth per node of 551, one notched MD mat had
  not reached half its peak force after the peak in 10 minutes): E, strength, strain at the peak,
  work to the stop, the notched mat's work of fracture and cuts per broken fibre, as a table (mean
  +- standard deviation over the seeds), and both laws' curves.
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import time
import warnings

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


def free_fibre(fibre, curve, e_sep, *, d=0.2e-6, stations_per_d=8, slender=20):
    """One free fibre of the MD law pulled by the quasi-static solver (sliding grips) past its peak;
    its strain mapped to the MD's L0 by the law's rest length."""
    from pdnet.quasistatic import fracture
    from pdnet.scenes.mats import single_fibre
    e, s, _ = curve
    h = d / stations_per_d
    m = single_fibre(slender * d, fibre, diameter=d, spacing=h, grip_width=2.5 * h, curve=(e, s, e_sep))
    law = m.lattice.law
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")     # plastic laws followed along their secant: none unloads before the peak
        run = fracture(m, area=m.lattice.area, grip="sliding", max_strain=1.2 * law.law_stretch(law.strain_at_peak))
    return {"strain": law.md_strain(run.strain), "stress": run.stress, "law": law, "lattice": m.lattice,
            "points": m.body.n, "events": run.extra["events"], "wall": run.wall_time}


def one_break(fibre, curve, e_sep, *, d=0.2e-6, stations_per_d=8, stations=10, rate=1e6, chunk=50):
    """The energy of one break: a fibre short enough not to snap back (``stations`` of h, its gauge
    half of them) pulled by the explicit engine at ``rate`` to well past separation; what its bonds
    dissipate from the peak on (:func:`pdnet.fibre_law.bond_dissipation`, from each bond's largest
    stretch) per unit area."""
    from pdnet import Simulation
    from pdnet.boundary import Velocity
    from pdnet.fibre_law import bond_dissipation
    from pdnet.scenes.mats import single_fibre
    e, s, _ = curve
    h = d / stations_per_d
    m = single_fibre(stations * h, fibre, diameter=d, spacing=h, grip_width=2.5 * h, curve=(e, s, e_sep))
    law, body = m.lattice.law, m.body
    y = body.positions[:, 1]
    bot, top = body.group("bottom"), body.group("top")
    gauge = float(y[top].min() - y[bot].max())
    speed = 0.5 * rate * gauge
    v0 = np.zeros_like(body.positions)
    v0[:, 1] = np.clip(rate * (y - 0.5 * (y[top].min() + y[bot].max())), -speed, speed)
    sim = Simulation(body, m.material, [Velocity("bottom", (0, -speed, 0)), Velocity("top", (0, speed, 0))],
                     initial_velocity=v0, bonds=m.bonds)
    A = m.lattice.area
    # to separation: the gap's strands open to the law's end, its ties until they pass their peak
    end = law.law.break_stretch * h + stations_per_d * h
    strain, stress, diss = [0.0], [0.0], [0.0]
    peak, peak_diss = 0.0, 0.0
    t0 = time.perf_counter()
    while 2.0 * speed * sim.time < end:
        sim.run(steps=chunk)
        r = sim.reactions()
        strain.append(2.0 * speed * sim.time / gauge)
        stress.append(0.5 * (r[1, 1] - r[0, 1]) / A)
        diss.append(bond_dissipation(sim))
        if stress[-1] > peak:
            peak, peak_diss = stress[-1], diss[-1]
    return {"strain": law.md_strain(np.array(strain)), "stress": np.array(stress), "dissipated": np.array(diss),
            "energy": (diss[-1] - peak_diss) / A, "law": law, "lattice": m.lattice, "rate": rate,
            "steps": sim.step, "wall": time.perf_counter() - t0, "points": body.n, "broken": sim.broken_bonds(),
            "length": stations * h}


def curve_errors(run, curve, e_sep):
    """(RMS error / MD peak, peak error, strain-at-peak error, (MD peak strain, MD peak, PD peak, its strain)).

    The RMS is taken on the MD curve's grid up to the lower of the two peaks' strains (past the
    fibre's own peak it has broken; the strain-at-peak error says how far apart the peaks are)."""
    e, s, _ = curve
    kp = int(np.argmax(s[e <= e_sep]))
    ep, sp = e[kp], s[kp]
    k = int(np.argmax(run["stress"]))
    peak, at = run["stress"][k], run["strain"][k]
    m = e <= min(ep, at)
    pd = np.interp(e[m], run["strain"][:k + 1], run["stress"][:k + 1])
    rms = math.sqrt(float(np.mean((pd - s[m]) ** 2))) / sp
    return rms, peak / sp - 1.0, at / ep - 1.0, (ep, sp, peak, at)


def spacing_table(fibre, curve, e_sep, d=0.2e-6, spacings=(12.5e-9, 25e-9, 50e-9, 100e-9, 200e-9, 400e-9)):
    """(h, break energy / G0 of strands and ties across one gap, ties' share / G0, snapped) of the law."""
    from pdnet.scenes.mats import FibreLattice
    out = []
    for h in spacings:
        lat = FibreLattice(fibre, d, h, curve=(curve[0], curve[1], e_sep))
        out.append((h, lat.law.break_energy / fibre.G0, lat._tie_work(lat.rho, lat.c, h, lat.tie_stiffness)
                    * lat.law.rising.energy(lat.law.rising.break_stretch) / fibre.G0, lat.law.snapped))
    return out


def quick_mat(fibre, curve=None, seed=1):
    from pdnet.scenes.mats import fibre_mat
    return fibre_mat((100e-6, 100e-6, 5e-6), fibre, diameter=2.5e-6, arrangement="random2d", phi=0.2, rng=seed,
                     grip_width=5e-6, curve=curve)


def step_cost(fibre, curve, e_sep, steps=200, pairs=12, stable=0.03, strain=0.0):
    """Seconds per step of the quick mat with the linear law and with the MD law, alternated in one
    process (both warmed up) until the last three ratios agree within ``stable``; returns
    (list of (linear, md) seconds per step, the median ratio, the share of the MD mat's bonds past
    their law's first segment). ``strain``: both mats stretched affinely by it along the pull before
    the steps (at 0.015 about a quarter of the MD law's bonds are past their first segment, 0.0077)."""
    from pdnet import Simulation
    from pdnet.boundary import Velocity
    sims = {}
    for name, c in (("linear", None), ("md", (curve[0], curve[1], e_sep))):
        m = quick_mat(fibre, c)
        sims[name] = Simulation(m.body, m.material, [Velocity("bottom", (0, -0.1, 0)), Velocity("top", (0, 0.1, 0))],
                                bonds=m.bonds)
        if strain:
            sim = sims[name]
            sim.x[:, 1] = sim.x0[:, 1] + strain * (sim.x0[:, 1] - sim.x0[:, 1].min())
        sims[name].run(steps=20)                 # compile and warm
    past = float(np.mean(sims["md"].bond_max_stretch > 0))
    rows, ratios = [], []
    for _ in range(pairs):
        row = []
        for name in ("linear", "md"):
            t0 = time.perf_counter()
            sims[name].run(steps=steps)
            row.append((time.perf_counter() - t0) / steps)
        rows.append(tuple(row))
        ratios.append(row[1] / row[0])
        last = ratios[-3:]
        if len(last) == 3 and max(last) / min(last) - 1.0 < stable:
            break
    return rows, float(np.median(ratios[-3:])), past


def dynamic_mats(fibre, curve, e_sep, seeds=(1, 2, 3), max_strain_md=0.4):
    """The quick random mat of each seed pulled dynamically to complete failure (as
    :func:`cuts_per_broken_fibre`) with both laws: the peak, the strain at the peak, the grips' work
    to the end per cross-section area (the work of fracture of the intact mat, J/m^2), the share of it
    dissipated (the rest is strain and kinetic energy left in the pieces), the cuts per broken fibre.
    Each run is printed as it ends."""
    from pdnet.paper.fibres import MAX_STRAIN, breaks_per_fibre
    from pdnet.protocols.mat_test import default_strain_rate, pull_mat
    out = {"linear": [], "md": []}
    for name, c, top in (("linear", None, MAX_STRAIN * fibre.failure_strain),
                         ("md", (curve[0], curve[1], e_sep), max_strain_md)):
        for seed in seeds:
            m = quick_mat(fibre, c, seed)
            res = pull_mat(m, strain_rate=default_strain_rate(m), max_strain=top, every=20, snapshots=8)
            area = 100e-6 * 5e-6
            d = {"seed": seed, "peak": res.peak[0], "strain_at_peak": res.peak[1], "work": res.work[-1] / area,
                 "dissipated": res.dissipated[-1] / res.work[-1], "cuts": breaks_per_fibre(m, res.snapshots[-1]),
                 "stopped": res.stopped, "end_strain": float(res.curve.strain[-1]), "steps": res.steps,
                 "wall": res.wall_time}
            out[name].append(d)
            print(f"  {name} law, seed {seed}: peak {d['peak'] / 1e6:.4g} MPa at {d['strain_at_peak']:.4f}, work "
                  f"{d['work']:.4g} J/m^2 ({100 * d['dissipated']:.1f} % dissipated), cuts per broken fibre "
                  f"{d['cuts']:.2f}, stopped at {d['stopped']} (strain {d['end_strain']:.3f}), {d['steps']} steps, "
                  f"{d['wall']:.0f} s", flush=True)
    return out


def cuts_per_broken_fibre(fibre, curve, e_sep, max_strain_md=0.4):
    """The quick random mat pulled dynamically at the pipeline's rate (``default_strain_rate``, 20
    transits) with the linear and the MD law: separate damaged stretches per broken fibre at the end
    (``pdnet.paper.fibres.breaks_per_fibre``). The linear mat to the pipeline's 3 eps_f, the MD mat
    to ``max_strain_md`` (its fibres separate far later); both stop at complete failure."""
    from pdnet.paper.fibres import MAX_STRAIN, breaks_per_fibre
    from pdnet.protocols.mat_test import default_strain_rate, pull_mat
    out = {}
    for name, c, top in (("linear", None, MAX_STRAIN * fibre.failure_strain),
                         ("md", (curve[0], curve[1], e_sep), max_strain_md)):
        m = quick_mat(fibre, c)
        rate = default_strain_rate(m)
        res = pull_mat(m, strain_rate=rate, max_strain=top, every=20, snapshots=8)
        out[name] = {"cuts": breaks_per_fibre(m, res.snapshots[-1]), "rate": rate, "steps": res.steps,
                     "wall": res.wall_time, "stopped": res.stopped, "peak": res.peak, "curve": res.curve}
    return out


def mats_quasi_static(fibre, curve, e_sep, seeds=(1, 2, 3), stop_fraction=0.05, max_teeth=32, window=1e-6):
    """The quick random mat (intact, and with the paper's centre crack a/W = 0.4) pulled quasi-statically
    until the force falls below ``stop_fraction`` of its peak with the linear and with the MD law (its
    saw-tooth at most ``max_teeth`` teeth: :meth:`pdnet.law.BondLaw.teeth`; the MD law's bonds whose next
    tooth is within ``window`` of an event's load break in that event), for each seed: E, the
    peak, the strain at the peak, the work per volume of the intact mat to the stop, the notched
    mat's work of fracture per ligament area and its cuts per broken fibre. Each run is printed as it
    ends."""
    from pdnet.protocols.mat_fracture import fracture_mat
    from pdnet.scenes import centre_crack
    out = {"linear": [], "md": []}
    for name, c in (("linear", None), ("md", (curve[0], curve[1], e_sep))):
        for seed in seeds:
            rec = {"seed": seed}
            for run, cracks in (("intact", ()), ("notched", (centre_crack((100e-6, 100e-6, 5e-6), 40e-6, 90.0),))):
                m = fibre_mat_of(fibre, c, seed, cracks)
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")          # the secant unloading of the plastic law, said below
                    t0 = time.perf_counter()
                    r = fracture_mat(m, crack=cracks[0] if cracks else None, stop_fraction=stop_fraction,
                                     max_teeth=max_teeth, window=window if c is not None else 1e-6)
                e, s = r.run.strain, r.run.stress
                rec[run] = {"E": r.E, "peak": r.peak_stress, "strain_at_peak": r.peak_strain,
                            "work_per_volume": float(np.sum(0.5 * (s[1:] + s[:-1]) * np.diff(e))),
                            "work_of_fracture": r.work_of_fracture, "events": int(r.run.extra["events"]),
                            "cuts_per_broken_fibre": float(np.mean(r.cuts_per_fibre[r.cuts_per_fibre > 0]))
                            if np.any(r.cuts_per_fibre > 0) else 0.0,
                            "wall": time.perf_counter() - t0, "strain": e.tolist(), "stress": s.tolist()}
                d = rec[run]
                print(f"  {name} law, seed {seed}, {run}: E {d['E'] / 1e6:.4g} MPa, peak {d['peak'] / 1e6:.4g} MPa at "
                      f"{d['strain_at_peak']:.4f}, {d['events']} events, {d['wall']:.1f} s", flush=True)
            out[name].append(rec)
    return out


def fibre_mat_of(fibre, curve, seed, cracks):
    from pdnet.scenes.mats import fibre_mat
    return fibre_mat((100e-6, 100e-6, 5e-6), fibre, diameter=2.5e-6, arrangement="random2d", phi=0.2, rng=seed,
                     grip_width=5e-6, curve=curve, cracks=cracks)


def mats_figure(path, mats, stop_fraction, max_teeth):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, run in zip(axes, ("intact", "notched")):
        for name, colour in (("linear", "tab:blue"), ("md", "tab:red")):
            for k, rec in enumerate(mats[name]):
                d = rec[run]
                ax.plot(100 * np.asarray(d["strain"]), np.asarray(d["stress"]) / 1e6, color=colour, lw=1,
                        alpha=0.9 if k == 0 else 0.45,
                        label=f"{'MD' if name == 'md' else 'linear'} law (seeds {', '.join(str(r['seed']) for r in mats[name])})"
                        if k == 0 else None)
        ax.set_xlabel("strain of the mat (grip displacement / gauge) [%]")
        ax.set_ylabel("nominal stress of the mat [MPa]")
        ax.set_title("intact" if run == "intact" else "centre crack, a/W = 0.4")
        ax.set_xlim(left=0)
        ax.set_ylim(bottom=0)
        ax.legend(fontsize=8)
    fig.suptitle(f"quick random2d mat (100 x 100 x 5 um, d_f 2.5 um, phi 0.2), quasi-static to {stop_fraction:g} of the "
                 f"peak force after it (MD law: {max_teeth} teeth)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--fibre-only", action="store_true", help="the free fibre only: no step cost, no mats")
    ap.add_argument("--no-mats", action="store_true", help="skip the mats' dynamic pulls (cuts per broken fibre)")
    ap.add_argument("--figure", default=None, help="write the MD curve against the PD fibre's (PNG)")
    ap.add_argument("--mats-only", action="store_true",
                    help="only the quick mats pulled quasi-statically with both laws (the table and --mats-figure)")
    ap.add_argument("--mats-figure", default=None, help="write both laws' mat curves (PNG)")
    ap.add_argument("--mats-data", default=None, help="--mats-only: write every run's numbers and curve (JSON)")
    ap.add_argument("--max-teeth", type=int, default=32,
                    help="--mats-only: the MD law's saw-tooth in the quasi-static solver, at most this many teeth")
    ap.add_argument("--window", type=float, default=1e-6,
                    help="--mats-only: the MD law's event window (pdnet paper uses 1e-3: MD_LAW_WINDOW)")
    ap.add_argument("--stop-fraction", type=float, default=0.05,
                    help="--mats-only: stop each pull when the force falls below this fraction of its peak")
    ap.add_argument("--dynamic-mats", action="store_true",
                    help="only the quick mats of seeds 1-3 pulled dynamically to complete failure with both laws")
    args = ap.parse_args(argv)
    if args.dynamic_mats:
        print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}", flush=True)
        _, fibre, curve, e_sep = md_inputs()
        mats = dynamic_mats(fibre, curve, e_sep)
        print("| quantity | linear law | MD law | MD / linear |\n|---|---|---|---|")
        for k, unit, label in (("peak", 1e6, "strength [MPa]"), ("strain_at_peak", 0.01, "strain at peak [%]"),
                               ("work", 1.0, "grips' work to the end per cross-section [J/m^2]"),
                               ("dissipated", 0.01, "dissipated share of that work [%]"),
                               ("cuts", 1.0, "cuts per broken fibre")):
            a, b = (np.array([r[k] for r in mats[n]], dtype=float) / unit for n in ("linear", "md"))
            print(f"| {label} | {a.mean():.4g} +- {a.std(ddof=1):.2g} | {b.mean():.4g} +- {b.std(ddof=1):.2g} | "
                  f"{b.mean() / a.mean():.3g} |")
        print("ended at complete failure: " + ", ".join(
            f"{n} law {sum(r['stopped'] == 'failure' for r in mats[n])} of {len(mats[n])}" for n in mats)
            + " (the others at the strain limit: 3 eps_f linear, 40 % MD)")
        print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
        return
    if args.mats_only:
        print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}", flush=True)
        _, fibre, curve, e_sep = md_inputs()
        print(f"the MD law's saw-tooth at most {args.max_teeth} teeth, window {args.window:g}; each pull to "
              f"{args.stop_fraction} of its peak force", flush=True)
        mats = mats_quasi_static(fibre, curve, e_sep, stop_fraction=args.stop_fraction, max_teeth=args.max_teeth,
                                 window=args.window)
        keys = (("intact", "E", 1e6, "E [MPa]"), ("intact", "peak", 1e6, "strength [MPa]"),
                ("intact", "strain_at_peak", 0.01, "strain at peak [%]"),
                ("intact", "work_per_volume", 1e3, "work to the stop [kJ/m^3]"),
                ("notched", "peak", 1e6, "notched peak [MPa]"),
                ("notched", "work_of_fracture", 1, "work of fracture, a/W 0.4 [J/m^2]"),
                ("notched", "cuts_per_broken_fibre", 1, "cuts per broken fibre (notched)"))
        print("| quantity | linear law | MD law | MD / linear |\n|---|---|---|---|")
        def column(name, run, k, unit):             # None (no work of fracture before 0.05 of the peak): nan
            return np.array([np.nan if r[run][k] is None else r[run][k] for r in mats[name]], dtype=float) / unit

        def cell(v):
            return "n/a" if np.isnan(v).any() else f"{v.mean():.4g} +- {v.std(ddof=1):.2g}"
        for run, k, unit, label in keys:
            a, b = column("linear", run, k, unit), column("md", run, k, unit)
            ratio = "n/a" if np.isnan(a).any() or np.isnan(b).any() else f"{b.mean() / a.mean():.3g}"
            print(f"| {label} | {cell(a)} | {cell(b)} | {ratio} |")
        walls = {n: sum(r[x]["wall"] for r in mats[n] for x in ("intact", "notched")) for n in mats}
        print(f"wall: linear {walls['linear']:.0f} s, md {walls['md']:.0f} s (3 seeds, intact and notched); load "
              f"average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
        if args.mats_figure:
            mats_figure(args.mats_figure, mats, args.stop_fraction, args.max_teeth)
        if args.mats_data:
            import json
            with open(args.mats_data, "w") as fh:
                json.dump({"stop_fraction": args.stop_fraction, "max_teeth": args.max_teeth, "mats": mats}, fh)
        return
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}", flush=True)
    p, fibre, curve, e_sep = md_inputs()
    run = free_fibre(fibre, curve, e_sep)
    rms, dpeak, dstrain, (ep, sp, peak, at) = curve_errors(run, curve, e_sep)
    law, lat = run["law"], run["lattice"]
    print(f"MD: E {fibre.E / 1e9:.4g} GPa, nominal stress {curve[1][0] / 1e6:.3g} MPa at zero strain, peak "
          f"{sp / 1e6:.4g} MPa at {ep:.4g}, G0 {fibre.G0:.4g} J/m^2, separation at {e_sep:.4g}, strain rate "
          f"{p.curve.strain_rate.value:.3g} 1/s")
    print(f"law: {len(law.law.strain)} nodes, rest length at MD strain {law.rest_strain:.4g}, softening length "
          f"{law.softening_length * 1e9:.3g} nm, h {lat.spacing * 1e9:.3g} nm, break energy of the table "
          f"(strands and ties) {law.break_energy / fibre.G0:.4f} G0 (snap-back: {law.snapped})")
    print(f"free fibre (quasi-static): d {lat.diameter * 1e6:.3g} um, L {20 * lat.diameter * 1e6:.3g} um, "
          f"{run['points']} points, {run['events']} events, {run['wall']:.1f} s; peak {peak / 1e6:.4g} MPa at "
          f"MD strain {at:.4g}", flush=True)
    brk = one_break(fibre, curve, e_sep)
    dg = brk["energy"] / fibre.G0 - 1.0
    print(f"one break (explicit, {brk['length'] * 1e9:.0f} nm fibre, {brk['points']} points, rate "
          f"{brk['rate']:.3g} 1/s, {brk['steps']} steps, {brk['wall']:.1f} s): {brk['broken']} bonds broken, "
          f"dissipated from the peak {brk['energy']:.4g} J/m^2 = {brk['energy'] / fibre.G0:.4f} G0", flush=True)
    print("break energy of the table over the spacing (d 0.2 um): "
          + "; ".join(f"h {h * 1e9:.4g} nm: {g:.3f} G0 (ties {tg:.3f}{', snaps back' if sn else ''})"
                      for h, g, tg, sn in spacing_table(fibre, curve, e_sep)))
    if args.figure:
        figure(args.figure, run, brk, curve, e_sep)
    cost, cuts = ", step cost n/a x PMB", "cuts per broken fibre n/a (linear n/a)"
    if not args.fibre_only:
        rows, ratio, _ = step_cost(fibre, curve, e_sep)
        print("step [ms] linear / md: " + ", ".join(f"{a * 1e3:.3f} / {b * 1e3:.3f}" for a, b in rows))
        rows_l, ratio_l, past = step_cost(fibre, curve, e_sep, strain=0.015)
        print(f"stretched by 1.5 % ({100 * past:.0f} % of the MD mat's bonds past their first segment), step [ms] "
              "linear / md: " + ", ".join(f"{a * 1e3:.3f} / {b * 1e3:.3f}" for a, b in rows_l))
        print(f"load average after the step cost: {' '.join(f'{x:.2f}' for x in os.getloadavg())}", flush=True)
        cost = f", step cost {ratio:.3f} x PMB (stretched 1.5 %: {ratio_l:.3f} x)"
        if not args.no_mats:
            c = cuts_per_broken_fibre(fibre, curve, e_sep)
            for name, r in c.items():
                print(f"quick random mat, {name} law: rate {r['rate']:.3g} 1/s, {r['steps']} steps, {r['wall']:.0f} s, "
                      f"stopped at {r['stopped']}, peak {r['peak'][0] / 1e6:.3g} MPa at {r['peak'][1]:.4f}, "
                      f"cuts per broken fibre {r['cuts']:.2f}")
            cuts = f"cuts per broken fibre {c['md']['cuts']:.2f} (linear {c['linear']['cuts']:.2f})"
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print(f"md fibre law: curve err {100 * rms:.2f} % of peak, peak err {100 * dpeak:.2f} %, strain at peak err "
          f"{100 * dstrain:.2f} %, break energy err {100 * dg:.2f} %, {cuts}{cost}")


def figure(path, run, brk, curve, e_sep):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    e, s, b = curve
    law = run["law"]
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, top in zip(axes, (0.1, e_sep * 1.05)):
        m = e <= top
        ax.fill_between(e[m], (s[m] - 2 * b[m]) / 1e6, (s[m] + 2 * b[m]) / 1e6, color="0.8", label="MD +- 2 s.e.")
        ax.plot(e[m], s[m] / 1e6, "k-", lw=1, label="MD (kg_pristine), nominal")
        ls = np.asarray(law.law.strain)
        k = law.md_strain(ls) <= top
        ax.plot(law.md_strain(ls[k]), np.asarray(law.law.phi)[k] * law.E / 1e6, "b--", lw=1,
                label="bond law phi(s) E (s: one gap's stretch)")
        ax.set_xlim(0, top)
        ax.set_xlabel("engineering strain of the MD cell (from L0) [-]")
        ax.set_ylabel("nominal stress [MPa]")
    axes[0].plot(run["strain"], run["stress"] / 1e6, "r-", lw=1.2, label="PD free fibre, quasi-static (4 um)")
    axes[1].plot(brk["strain"], brk["stress"] / 1e6, "m-", lw=1,
                 label=f"PD fibre of {brk['length'] * 1e9:.0f} nm, explicit (strain of its gauge)")
    axes[0].set_title("to the peak")
    axes[1].set_title("to separation")
    axes[0].legend(fontsize=7)
    axes[1].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


if __name__ == "__main__":
    sys.exit(main())
