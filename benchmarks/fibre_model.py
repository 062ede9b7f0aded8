"""The fibre model against closed forms: one fibre, then mats of it (prints the checks).

    python benchmarks/fibre_model.py                 # ~2-4 min on 2 cores
    python benchmarks/fibre_model.py --size 150      # mats of 150 x 150 x 5 um

The fibre is the shipped pristine bead-spring fibre (``../shared/md/kg_pristine``) analysed by
mdparams at the README's LJ scales (E_f, sigma_f = peak stress, G0); the mat fibres are d = 2 um.
References: E_f A and E_f pi d^4/64 (closed forms), sigma_f and G0 A (the fibre's own), phi E_f
and phi sigma_f (fibres in parallel), the affine (Cox) modulus of each mat's own fibre directions.

Writes the mats' stress-strain curves and the checks to benchmarks/data/fibre_model.json (plotted by
benchmarks/fibre_mats_plot.py). The last line is, exactly:
fibre model: EA err X %, EI err Y %, strength err Z %, G0 err W %, aligned E/(phi Ef) A, random2d E/E_affine B, random3d E/E_affine C
"""
from __future__ import annotations

import argparse
import json
import math
import os
import time

import numpy as np

from pdnet.analysis.mechanics import young_modulus
from pdnet.protocols import break_quasi_static, pull_mat
from pdnet.quasistatic import relax
from pdnet.scenes.mats import FibreLattice, FibreProperties, fibre_mat, single_fibre
from pdnet.solver import BodyForce, Fixed, Simulation

HERE = os.path.dirname(os.path.abspath(__file__))
MD = os.path.join(HERE, "..", "..", "shared", "md", "kg_pristine")
DATA = os.path.join(HERE, "data", "fibre_model.json")
LJ = (0.5e-9, 4.0e-21, 1.66e-25)        # the README's LJ scales: sigma [m], epsilon [J], mass [kg]


def md_fibre():
    """(FibreProperties, MD fibre diameter 2 R0 [m]) from the shipped pristine run."""
    import mdparams
    p = mdparams.analyze(os.path.join(MD, "log.lammps"), os.path.join(MD, "dump.fibre.lammpstrj"), types=[1],
                         lj_scales=LJ)
    from pdnet.units import to_si
    return FibreProperties.from_md(p), 2.0 * to_si(p.R0.value, p.R0.unit)


def axial_and_strength(f, d, h):
    """A free fibre (L = 20 d) pulled at a rate 100x below one wave transit per failure strain."""
    L = 20 * d
    m = single_fibre(L, f, diameter=d, spacing=h, grip_width=2.5 * h)
    rate = f.failure_strain / (100 * L / f.wave_speed)
    r = pull_mat(m, strain_rate=rate, max_strain=1.5 * f.failure_strain, area=m.lattice.area, every=10)
    E = young_modulus(r.curve, strain_window=(0.1 * f.failure_strain, 0.8 * f.failure_strain)).E
    return E / f.E - 1.0, r.peak[0] / f.strength - 1.0, r


def bending(f, d, h, slender=20):
    """A cantilever (L = slender d) under a tip load: EI = F L^3 / (3 delta)."""
    L = slender * d
    m = single_fibre(L, f, diameter=d, spacing=h)
    y = m.body.positions[:, 1]
    m.body.add_group("clamp", y < 2 * h)
    tip = m.body.add_group("tip", y > y.max() - 0.5 * h)
    F = 1e-3 * f.E * m.lattice.I / L**2            # a tip deflection of ~1e-3 L
    sim = Simulation(m.body, m.material, [Fixed("clamp"), BodyForce((F / (tip.size * m.lattice.volume), 0, 0), "tip")],
                     bonds=m.bonds)
    _, _, ok = relax(sim, tol=1e-8, max_iter=3_000_000)
    arm = y[tip].mean() - (y[m.body.group("clamp")].max() + 0.5 * h)
    EI = F * arm**3 / (3 * sim.displacements[tip, 0].mean())
    return EI / (f.E * m.lattice.I) - 1.0, ok


def break_energy(f, d, h=None):
    """Quasi-static break of a fibre with a weakest middle section: broken-bond energy / (G0 A)."""
    lat = FibreLattice(f, d, h)
    # 16 stations: the energy of one break does not depend on the length (the stored elastic energy is
    # released, not dissipated); halves much longer than ~10 stations relax too slowly after the break
    m = single_fibre(16 * lat.spacing, f, diameter=d, spacing=lat.spacing, grip_width=2 * lat.spacing)
    # linear up to the first break: one step to 99 % of the failure strain, then 0.05 % steps
    r = break_quasi_static(m, start_strain=0.99 * f.failure_strain, max_strain=1.1 * f.failure_strain, steps=220,
                           tol=1e-5)
    return r.broken_energy / (f.G0 * lat.area) - 1.0, r, lat


def mat_modulus(f, d, arrangement, size, seed=1, **kw):
    m = fibre_mat(size, f, diameter=d, arrangement=arrangement, rng=seed, grip_width=5e-6, **kw)
    rate = 2 * f.failure_strain / (40 * size[1] / f.wave_speed)     # 40 transits: the rate study
    t0 = time.perf_counter()
    r = pull_mat(m, strain_rate=rate, max_strain=3 * f.failure_strain, every=20)
    wall = time.perf_counter() - t0
    lo = 0.05 * f.failure_strain
    fit = young_modulus(r.curve, strain_window=(lo, 0.5 * r.peak[1]))
    return m, r, fit.E, wall


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--size", type=float, default=100.0, help="mat side 2W = 2L [um] (default 100)")
    ap.add_argument("--diameter", type=float, default=2.0, help="mat fibre diameter [um] (default 2)")
    a = ap.parse_args(argv)
    print(f"load average before: {os.getloadavg()}")
    f, d_md = md_fibre()
    d = a.diameter * 1e-6
    h = 0.5 * d
    print(f"fibre ({f.source}): E_f {f.E / 1e9:.4g} GPa, sigma_f {f.strength / 1e6:.4g} MPa, G0 {f.G0:.4g} J/m^2, "
          f"failure strain {f.failure_strain:.4f}; MD diameter {d_md * 1e9:.3g} nm")
    print(f"E_f G0 / sigma_f^2 = {f.E * f.G0 / f.strength**2 * 1e6:.4g} um; derived station spacing "
          f"(horizon) of the MD-sized fibre {FibreLattice.derived_spacing_for(f, d_md) * 1e6:.4g} um; "
          f"of a d = {a.diameter:g} um fibre: "
          f"{'none (its ties alone dissipate more than G0)' if math.isnan(FibreLattice.derived_spacing_for(f, d)) else FibreLattice.derived_spacing_for(f, d) * 1e6}")
    lat = FibreLattice(f, d, h)
    print(f"mat fibre d = {a.diameter:g} um, h = {h * 1e6:.3g} um: strand radius {lat.rho / d:.4f} d, "
          f"a break dissipates G_h = {lat.G_break / f.G0:.3g} G0 (bond sum)")

    ea, st, r = axial_and_strength(f, d, h)
    print(f"free fibre (L = 20 d, {r.n_points} points, {r.steps} steps): E A err {100 * ea:+.3f} %, "
          f"strength err {100 * st:+.3f} % (weakest-link scatter 0.2 %)")
    eis = []
    for slender in (20, 40):
        ei, ok = bending(f, d, h, slender)
        eis.append(ei)
        print(f"cantilever L = {slender} d: EI err {100 * ei:+.2f} % (converged {ok})")
    g, rb, latm = break_energy(f, 0.2e-6)
    print(f"break of a d = 0.2 um fibre at its derived horizon (h = {latm.spacing * 1e6:.4g} um): "
          f"{rb.broken[-1]} bonds broken, energy / (G0 A) - 1 = {100 * g:+.2f} % (converged {rb.converged})")
    gm, rbm, _ = break_energy(f, d, h)
    print(f"break of the d = {a.diameter:g} um fibre at h = {h * 1e6:.3g} um: {rbm.broken[-1]} bonds broken, "
          f"energy / (G0 A) = {1 + gm:.3g} (bond sum G_h / G0 = {lat.G_break / f.G0:.3g})")

    size = (a.size * 1e-6, a.size * 1e-6, 5e-6)
    out = {}
    for arr in ("aligned", "random2d", "random3d"):
        m, r, E, wall = mat_modulus(f, d, arr, size)
        Eaff = m.affine_modulus()
        out[arr] = (m, r, E, Eaff)
        print(f"{arr}: {m.info.summary()}")
        print(f"  {r.n_points} points, {r.n_bonds} bonds, {r.steps} steps, {wall:.3g} s: E {E / 1e6:.4g} MPa, "
              f"E/(phi E_f) {E / (m.info.phi * f.E):.4f}, phi_fibres/phi {m.info.phi_fibres / m.info.phi:.4f}, "
              f"E_affine/(phi_fibres E_f) {Eaff / (m.info.phi_fibres * f.E):.4f}, "
              f"E/E_affine {E / Eaff:.4f}, strength {r.peak[0] / 1e6:.4g} MPa = "
              f"{r.peak[0] / (m.info.phi * f.strength):.4f} phi sigma_f at strain {r.peak[1]:.4f}")
    al = out["aligned"]
    record = {"fibre": {"E": f.E, "strength": f.strength, "G0": f.G0, "failure_strain": f.failure_strain},
              "diameter": d, "spacing": h, "size": list(size), "checks": {
                  "EA_err": ea, "EI_err_20d": eis[0], "EI_err_40d": eis[1], "strength_err": st, "G0_err": g},
              "mats": {arr: {"phi": m.info.phi, "phi_fibres": m.info.phi_fibres, "E": E, "E_affine": Eaff,
                             "strength": r.peak[0], "strain": r.curve.strain.tolist(),
                             "stress": r.curve.stress.tolist(), "n_fibres": m.info.n_fibres}
                       for arr, (m, r, E, Eaff) in out.items()}}
    with open(DATA, "w") as fh:
        json.dump(record, fh, indent=1, default=float)
    print(f"load average after: {os.getloadavg()}")
    print(f"fibre model: EA err {100 * abs(ea):.3f} %, EI err {100 * abs(eis[0]):.2f} %, strength err "
          f"{100 * abs(st):.3f} %, G0 err {100 * abs(g):.2f} %, aligned E/(phi Ef) {al[2] / (al[0].info.phi * f.E):.4f}, "
          f"random2d E/E_affine {out['random2d'][2] / out['random2d'][3]:.4f}, "
          f"random3d E/E_affine {out['random3d'][2] / out['random3d'][3]:.4f}")


if __name__ == "__main__":
    main()
