"""Fracture validation of the engine on a homogeneous PMB plate (makes docs/validation.md's tables).

1. Mode I: a single-layer plate 500 x 500 um (thickness t = dx) with a centre crack 2a = 200 um,
   pulled at 1 um/us; K_IC = Eq. 24 at the peak stress, against the LEFM value sqrt(E G0) of the
   plate's own constants, for a horizon refinement (delta/a -> 0 at m = delta/dx = 4) and a grid
   refinement (m = 4, 6, 8 at delta = 20 um).
2. Mixed mode: the crack at beta = 60 deg from the load; the measured extension angle theta_0
   against the maximum-tangential-stress angle.

Closed forms for a single layer of points (in-plane bonds only, dV = t dA, t << delta), from the
PMB pair potential w = c s^2 |xi| / 2:
  uniaxial-strain modulus  C11 = pi c t delta^3 / 8,  2D bond-based nu = 1/3 (plane stress),
  so E = C11 (1 - nu^2) = pi c t delta^3 / 9;
  fracture energy (work to break every bond crossing a unit crack area at s00)
  G0 = c s00^2 t delta^4 / 4.
The plate constants are chosen for E = 257 MPa, G0 = 0.0242 J/m^2 (the paper's PLA c and s00 at
delta = 60 um, t = 5 um), with alpha = 0 (a constant critical stretch, which is what G0 assumes).

    .venv/bin/python benchmarks/validation_fracture.py            # about 5 minutes on 2 cores

The mixed-mode plate alone, at chosen (dx, delta) pairs in um and strip speeds, with the angle
measured in several windows (the convergence table of docs/validation.md):

    NUMBA_NUM_THREADS=1 .venv/bin/python benchmarks/validation_fracture.py --mixed 1.25:5 docs/figures
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

import pdnet  # noqa: E402
from pdnet import scenes  # noqa: E402
from pdnet import analysis as A  # noqa: E402
from pdnet.protocols import tensile_test  # noqa: E402

E_TARGET = 257e6       # [Pa]
G_TARGET = 0.0242      # [J/m^2]
RHO = 1250.0           # [kg/m^3]
L = 500e-6             # plate side [m]
A_HALF = 100e-6        # a [m]
STRIP = 50e-6          # [m]
SPEED = 0.05           # [m/s] strip speed of the validation runs (quasi-static; see the rate table)


def slab_material(delta: float, t: float, *, E: float = E_TARGET, G: float = G_TARGET) -> pdnet.PMB:
    """PMB constants of a single layer (thickness t) with in-plane E and G0 (closed forms above)."""
    c = 9.0 * E / (math.pi * t * delta**3)
    s00 = math.sqrt(4.0 * G / (c * t * delta**4))
    return pdnet.PMB(c, delta, s00, alpha=0.0, density=RHO)


def plate_run(dx: float, delta: float, beta: float | None, t_end: float = 1.2e-6, safety: float = 0.5,
              speed: float = 1.0):
    body = scenes.plate(L, L, dx, dx)
    if beta is not None:
        body.cracks.append(scenes.centre_crack((L, L, dx), 2 * A_HALF, beta))
    mat = slab_material(delta, dx)
    run = tensile_test(body, mat, speed=speed, strip=STRIP, area=L * dx, t_end=t_end / speed, safety=safety,
                         every=max(1, int(round(2 / speed))), snapshot_every=5)
    return body, mat, run


def mode_one(dx, delta, speed=SPEED):
    t0 = time.perf_counter()
    body, mat, run = plate_run(dx, delta, 90.0, speed=speed)
    peak, _ = A.tensile_strength(run.curve)
    k = A.k_i_centre_crack(peak, A_HALF, 0.5 * L)
    return {"dx": dx, "delta": delta, "m": delta / dx, "points": body.n, "bonds": run.n_bonds,
            "peak": peak, "K": k, "K_lefm": A.lefm_toughness(E_TARGET, G_TARGET), "steps": run.steps,
            "wall": time.perf_counter() - t0}


def intact_modulus(dx, delta, speed=SPEED, volume_correction=None):
    body = scenes.plate(L, L, dx, dx)
    run = tensile_test(body, slab_material(delta, dx), speed=speed, strip=STRIP, area=L * dx,
                         t_end=0.25e-6 / speed, safety=0.5, every=max(1, int(round(2 / speed))),
                         snapshot_every=5, volume_correction=volume_correction)
    fit = A.young_modulus(run.curve)
    return fit


def mixed(dx, delta, speed=SPEED):
    t0 = time.perf_counter()
    body, mat, run = plate_run(dx, delta, 60.0, t_end=1.5e-6, speed=speed)
    c = run.curve
    k = int(np.argmax(c.stress))
    region = ((delta, STRIP + delta), (L - delta, L - STRIP - delta))
    out = []
    # the path when each tip has grown by about 3 horizons (before the far edges interfere)
    track = A.track_tips(run.positions, run.snapshots, run.snapshot_times, body.cracks[0], region=region)
    ext = track.extension().min(axis=1)
    j = int(np.argmax(ext >= 3.0 * delta)) if np.any(ext >= 3.0 * delta) else len(ext) - 1
    theta = A.extension_angle(run.positions, run.snapshots[j], body.cracks[0], r_min=delta,
                              r_max=3.0 * delta, region=region)
    out = {"dx": dx, "delta": delta, "theta0": theta, "t": run.snapshot_times[j], "peak": c.stress[k],
           "points": body.n, "bonds": run.n_bonds, "wall": time.perf_counter() - t0, "steps": run.steps,
           "positions": run.positions, "damage": run.snapshots[j], "crack": body.cracks[0],
           "snapshots": run.snapshots, "times": run.snapshot_times, "extension": ext, "region": region}
    return out


#: measurement windows of the convergence table: (label, r_min, r_max [m] given delta)
WINDOWS = (("1-3 delta", lambda d: (d, 3 * d)),
           ("1-2 delta", lambda d: (d, 2 * d)),
           ("2-4 delta", lambda d: (2 * d, 4 * d)),
           ("20-60 um", lambda d: (20e-6, 60e-6)))


def mixed_windows(r) -> dict:
    """theta_0 [deg] of a :func:`mixed` run in each of WINDOWS, at the snapshot where both tips have
    grown by 3 horizons (label "3 delta") and where they have grown by 60 um (label "60 um")."""
    ext = r["extension"]
    out = {}
    for when, reach in (("3 delta", 3.0 * r["delta"]), ("60 um", 60e-6)):
        j = int(np.argmax(ext >= reach)) if np.any(ext >= reach) else len(ext) - 1
        for label, win in WINDOWS:
            lo, hi = win(r["delta"])
            try:
                th = A.extension_angle(r["positions"], r["snapshots"][j], r["crack"], r_min=lo, r_max=hi,
                                       region=r["region"])
            except ValueError:
                th = float("nan")
            out[(when, label)] = (th, float(r["times"][j]))
    return out


def tip_figure(r, path, reach=60e-6, box=80e-6):
    """The damaged points near tip 1 in the crack's frame, when both tips have grown by ``reach``."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    ext = r["extension"]
    j = int(np.argmax(ext >= reach)) if np.any(ext >= reach) else len(ext) - 1
    p0, p1 = np.asarray(r["crack"].p0), np.asarray(r["crack"].p1)
    d = (p1 - p0) / np.linalg.norm(p1 - p0)
    rel = r["positions"][:, :2] - p1
    u = np.column_stack([rel @ d, rel @ np.array([-d[1], d[0]])]) * 1e6    # along, across [um]
    dmg = r["snapshots"][j]
    sel = (dmg > 0.4) & (np.abs(u[:, 0]) < box * 1e6) & (np.abs(u[:, 1]) < box * 1e6)
    fig, ax = plt.subplots(figsize=(4.2, 4.2))
    sc = ax.scatter(u[sel, 0], u[sel, 1], s=max(0.5, 30 * (r["dx"] / 5e-6) ** 2), c=dmg[sel], cmap="Reds",
                    vmin=0.0, vmax=1.0)
    ax.plot([-box * 1e6, 0], [0, 0], "k-", lw=2, label="pre-crack")
    L = box * 1e6
    th_mts = A.mts_angle_for_crack(60.0)
    lines = ((th_mts, "g--", f"MTS {th_mts:.1f} deg"), (-30.0, "b:", "perpendicular to the load (-30 deg)"),
             (r["theta0"], "m-", f"measured, 1-3 delta at 3 delta: {r['theta0']:.1f} deg"))
    for ang, style, lab in lines:
        t = np.radians(ang)
        ax.plot([0, L * np.cos(t)], [0, L * np.sin(t)], style, lw=1.2, label=lab)
    for k in (1, 3):
        ax.add_patch(plt.Circle((0, 0), k * r["delta"] * 1e6, fill=False, ls="-", lw=0.5, color="0.5"))
    ax.set_xlim(-0.25 * L, L)
    ax.set_ylim(-0.9 * L, 0.35 * L)
    ax.set_aspect("equal")
    ax.set_xlabel("along the pre-crack from its tip [um]")
    ax.set_ylabel("across the pre-crack [um]")
    ax.set_title(f"delta {r['delta'] * 1e6:.3g} um (dx {r['dx'] * 1e6:.3g} um), t = {r['times'][j] * 1e6:.2f} us;\n"
                 f"grey circles: 1 and 3 delta", fontsize=8)
    ax.legend(fontsize=6, loc="lower left")
    fig.colorbar(sc, ax=ax, shrink=0.6, label="damage")
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def mixed_table(cases, speeds, outdir):
    """The mixed-mode convergence table: one row per (dx, delta, speed), theta_0 in every window."""
    mts_inf = A.mts_angle_for_crack(60.0)
    print(f"## Mixed mode, beta = 60 deg: MTS theta_0 = {mts_inf:.1f} deg (infinite plate)")
    print()
    cols = [f"{lab} at {when}" for when in ("3 delta", "60 um") for lab, _ in WINDOWS]
    print("| dx [um] | delta [um] | speed [m/s] | points | steps | " + " | ".join(cols) + " | wall [s] |")
    print("|---" * (6 + len(cols)) + "|")
    from pdnet.analysis.figures import crack_angle_figure
    for dx, delta in cases:
        for v in speeds:
            r = mixed(dx, delta, speed=v)
            w = mixed_windows(r)
            cells = [f"{w[(when, lab)][0]:.1f} ({w[(when, lab)][1] * 1e6:.2f} us)"
                     for when in ("3 delta", "60 um") for lab, _ in WINDOWS]
            print(f"| {dx * 1e6:.3g} | {delta * 1e6:.3g} | {v:g} | {r['points']} | {r['steps']} | "
                  + " | ".join(cells) + f" | {r['wall']:.0f} |", flush=True)
            if outdir:
                tag = "" if v == SPEED else f"_v{v:g}"
                p = crack_angle_figure(r["positions"], r["damage"], r["crack"], r["theta0"], mts_inf,
                                       os.path.join(outdir, f"validation_mixed_dx{dx * 1e6:.3g}{tag}.png"),
                                       title=f"homogeneous plate, dx {dx * 1e6:.3g} um, "
                                             f"delta {delta * 1e6:.3g} um")
                print(f"figure: {p}", flush=True)
                p = tip_figure(r, os.path.join(outdir, f"validation_mixed_tip_dx{dx * 1e6:.3g}{tag}.png"))
                print(f"figure: {p}", flush=True)


def _pairs(text):
    try:
        return [tuple(float(v) * 1e-6 for v in item.split(":")) for item in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected DX:DELTA[,DX:DELTA...] in um, got {text!r}") from None


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    ap.add_argument("outdir", nargs="?", default="docs/figures", help="folder for the figures")
    ap.add_argument("--mixed", type=_pairs, metavar="DX:DELTA,...",
                    help="only the mixed-mode convergence table for these (dx, delta) pairs in um")
    ap.add_argument("--speeds", default=str(SPEED), help=f"strip speeds [m/s] of --mixed (default {SPEED})")
    args = ap.parse_args(argv)
    outdir = args.outdir
    os.makedirs(outdir, exist_ok=True)
    if args.mixed:
        mixed_table(args.mixed, [float(v) for v in args.speeds.split(",")], outdir)
        return
    print("## Mode I: K_IC (Eq. 24 at the peak stress) vs sqrt(E G0) =", f"{A.lefm_toughness(E_TARGET, G_TARGET):.1f} Pa m^0.5")
    print()
    print("### Loading rate (dx = 10 um, delta = 40 um)")
    print()
    print("| strip speed [m/s] | steps | K_IC / sqrt(E G0) | wall [s] |")
    print("|---|---|---|---|")
    for v in (1.0, 0.2, 0.05, 0.02):
        r = mode_one(10e-6, 40e-6, speed=v)
        print(f"| {v:g} | {r['steps']} | {r['K'] / r['K_lefm']:.3f} | {r['wall']:.0f} |", flush=True)
    print()
    print(f"### Refinement at {SPEED} m/s")
    print()
    print("| family | dx [um] | delta [um] | m | delta/a | points | bonds | peak stress [MPa] | K_IC [Pa m^0.5] | K_IC / sqrt(E G0) | wall [s] |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for family, cases in (("horizon (m = 4)", [(10e-6, 40e-6), (5e-6, 20e-6), (2.5e-6, 10e-6)]),
                          ("grid (delta = 20 um)", [(5e-6, 20e-6), (10e-6 / 3, 20e-6), (2.5e-6, 20e-6)])):
        for dx, delta in cases:
            r = mode_one(dx, delta)
            print(f"| {family} | {dx * 1e6:.3g} | {delta * 1e6:.3g} | {r['m']:.0f} | {delta / A_HALF:.2f} | "
                  f"{r['points']} | {r['bonds']} | {r['peak'] / 1e6:.4f} | {r['K']:.1f} | "
                  f"{r['K'] / r['K_lefm']:.3f} | {r['wall']:.0f} |", flush=True)
    print()
    print(f"## Intact plate at {SPEED} m/s: E (young_modulus, tangent window) vs the closed form {E_TARGET / 1e6:.0f} MPa")
    print()
    print("| dx [um] | delta [um] | volume factor | E [MPa] | E / closed form | r2 |")
    print("|---|---|---|---|---|---|")
    for dx, delta in ((5e-6, 20e-6), (2.5e-6, 10e-6)):
        for vc in (True, False):
            fit = intact_modulus(dx, delta, volume_correction=vc)
            print(f"| {dx * 1e6:.3g} | {delta * 1e6:.3g} | {'LAMMPS' if vc else 'off'} | {fit.E / 1e6:.1f} | "
                  f"{fit.E / E_TARGET:.3f} | {fit.r2:.4f} |", flush=True)
    print()
    mts_inf = A.mts_angle_for_crack(60.0)
    fi, fii = A.PAPER_FACTORS["F_I"], A.PAPER_FACTORS["F_II"]
    mts_fin = A.mts_angle(fi, fii)
    print(f"## Mixed mode at {SPEED} m/s, beta = 60 deg: MTS theta_0 = {mts_inf:.1f} deg (infinite plate), "
          f"{mts_fin:.1f} deg (with the paper's F_I, F_II at a/W = 0.4)")
    print()
    print("| dx [um] | delta [um] | points | bonds | theta_0 measured [deg] | at t [us] | wall [s] |")
    print("|---|---|---|---|---|---|---|")
    figs = []
    for dx, delta in ((5e-6, 20e-6), (2.5e-6, 10e-6)):
        r = mixed(dx, delta)
        print(f"| {dx * 1e6:.3g} | {delta * 1e6:.3g} | {r['points']} | {r['bonds']} | {r['theta0']:.1f} | "
              f"{r['t'] * 1e6:.3f} | {r['wall']:.0f} |", flush=True)
        from pdnet.analysis.figures import crack_angle_figure
        p = crack_angle_figure(r["positions"], r["damage"], r["crack"], r["theta0"], mts_inf,
                               os.path.join(outdir, f"validation_mixed_dx{dx * 1e6:.3g}.png"),
                               title=f"homogeneous plate, dx {dx * 1e6:.3g} um, delta {delta * 1e6:.3g} um")
        figs.append(p)
    print()
    for p in figs:
        print(f"figure: {p}")


if __name__ == "__main__":
    main()
