"""Figures of docs/fibre_model.md from the data files of the fibre-model benchmarks.

    python benchmarks/fibre_mats_plot.py

E_affine is the affine modulus of uniaxial strain (the grips hold x and z;
``python benchmarks/fibre_mats.py affine`` adds it to the recorded rows). Reads benchmarks/data/fibre_model.json (``benchmarks/fibre_model.py``: the three mats' stress-strain
curves) and benchmarks/data/fibre_mats.json (``benchmarks/fibre_mats.py``: the studies) and writes
docs/figures/fibre_mats_curves.png and docs/figures/fibre_mats_studies.png. Runs nothing.
"""
from __future__ import annotations

import json
import os

import numpy as np
from matplotlib.figure import Figure

HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.path.join(HERE, "data")
FIGS = os.path.join(HERE, "..", "docs", "figures")
MPA = 1e6


def curves(record: dict, path: str) -> None:
    """Stress-strain of the aligned / random2d / random3d mats with phi E_f, E_affine and phi sigma_f."""
    f = record["fibre"]
    fig = Figure(figsize=(11, 4.2), layout="constrained")
    ax, bx = fig.subplots(1, 2)
    colours = {"aligned": "C0", "random2d": "C1", "random3d": "C2"}
    for arr, m in record["mats"].items():
        e = 100 * np.asarray(m["strain"])
        s = np.asarray(m["stress"]) / MPA
        c = colours[arr]
        ax.plot(e, s, color=c, label=f"{arr} ({m['n_fibres']} fibres, phi = {m['phi']:.3f})")
        bx.plot(e, s, color=c, label=arr)
        # the affine (Cox) line of each mat, to the fibre's failure strain
        ee = np.array([0.0, 100 * f["failure_strain"]])
        bx.plot(ee, m["E_affine"] * ee / 100 / MPA, color=c, ls="--", lw=1,
                label=f"{arr}: E_affine = {m['E_affine'] / MPA:.0f} MPa")
    al = record["mats"]["aligned"]
    ax.axhline(al["phi"] * f["strength"] / MPA, color="0.4", ls=":", lw=1,
               label=f"phi sigma_f of the aligned mat = {al['phi'] * f['strength'] / MPA:.2f} MPa")
    ax.set_title(f"fibre mats {record['size'][0] * 1e6:.0f} x {record['size'][1] * 1e6:.0f} x "
                 f"{record['size'][2] * 1e6:.0f} um, d = {record['diameter'] * 1e6:.0f} um, pulled along y")
    ax.set_xlabel("strain [%]")
    ax.set_ylabel("nominal stress [MPa]")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    bx.set_xlim(0, 100 * 0.6 * f["failure_strain"])
    bx.set_ylim(0, 1.3 * al["E_affine"] * 0.6 * f["failure_strain"] / MPA)
    bx.set_title("small strain: each mat against its affine (Cox) modulus of uniaxial strain", fontsize=10)
    bx.set_xlabel("strain [%]")
    bx.set_ylabel("nominal stress [MPa]")
    bx.legend(fontsize=7)
    bx.grid(alpha=0.3)
    fig.savefig(path, dpi=130)


def studies(data: dict, path: str) -> None:
    """Junction stiffness, solid fraction, fibre horizon and loading rate (random2d mats)."""
    fig = Figure(figsize=(11, 8.4), layout="constrained")
    (a, b), (c, d) = fig.subplots(2, 2)

    rows = [r for r in data["junctions"]["rows"] if r["junction_strength"] == 1]
    rows.sort(key=lambda r: r["junction_stiffness"])
    k = [r["junction_stiffness"] for r in rows]
    a.semilogx(k, [r["E_over_affine"] for r in rows], "o-", color="C0", label="E / E_affine (uniaxial strain)")
    a.set_xlabel("junction stiffness / fibre's")
    a.set_ylabel("E / E_affine (uniaxial strain)", color="C0")
    a.set_ylim(0, 1)
    a2 = a.twinx()
    a2.semilogx(k, [r["strength"] / MPA for r in rows], "s--", color="C3", label="strength")
    a2.set_ylabel("strength [MPa]", color="C3")
    a2.set_ylim(0, 1.2 * max(r["strength"] for r in rows) / MPA)
    a.set_title("junction stiffness (junction strength = fibre's)")
    a.grid(alpha=0.3)

    rows = sorted(data["phi"]["rows"], key=lambda r: r["phi"])
    phi = np.array([r["phi"] for r in rows])
    E = np.array([r["E"] for r in rows]) / MPA
    Ea = np.array([r["E_affine"] for r in rows]) / MPA
    slope, icpt = np.polyfit(np.log(phi), np.log(E), 1)
    b.loglog(phi, E, "o", color="C0", label="E (measured)")
    b.loglog(phi, np.exp(icpt) * phi**slope, "-", color="C0", lw=1, label=f"fit: E ~ phi^{slope:.2f}")
    b.loglog(phi, Ea, "s--", color="0.4", lw=1, label="E_affine, uniaxial strain (slope ~1)")
    b.set_xlabel("solid fraction phi")
    b.set_ylabel("E [MPa]")
    b.set_title("solid fraction (fused junctions)")
    b.legend(fontsize=8)
    b.grid(alpha=0.3, which="both")

    rows = sorted(data["horizon"]["rows"], key=lambda r: r["spacing"])
    h = np.array([r["spacing"] for r in rows]) * 1e6
    c.plot(h, [r["G_break_over_G0"] for r in rows], "o-", color="C2", label="G_h / G0 of one fibre break")
    c.plot(h, [r["strength"] / MPA for r in rows], "s-", color="C3", label="mat strength [MPa]")
    c.plot(h, [r["work_of_fracture"] / 1e4 for r in rows], "^-", color="C4",
           label="work of fracture [10 kJ/m^3]")
    c.axhline(1.0, color="C2", ls=":", lw=1, label="G_h / G0 = 1 (the fibre's G0)")
    c.set_xlabel("fibre horizon (station spacing) h [um]")
    c.set_ylabel("value (units in the legend)")
    c.set_xlim(0, 1.1 * h.max())
    c.set_ylim(0, None)
    c.set_title("fibre horizon, d = 2 um (derived h: none at this d)")
    c.legend(fontsize=8)
    c.grid(alpha=0.3)

    rows = sorted(data["rate"]["rows"], key=lambda r: r["transits"])
    t = [r["transits"] for r in rows]
    d.semilogx(t, [r["strength"] / MPA for r in rows], "s-", color="C3", label="strength [MPa]")
    d.semilogx(t, [r["E"] / 1e8 for r in rows], "o-", color="C0", label="E [100 MPa]")
    d.set_xlabel("wave transits of the mat to 2 x the fibre's failure strain")
    d.set_ylabel("value (units in the legend)")
    d.set_ylim(0, None)
    d.set_title("loading rate (slower to the right)")
    d.legend(fontsize=8)
    d.grid(alpha=0.3, which="both")
    fig.suptitle("random2d fibre mats, 100 x 100 x 5 um, d = 2 um, h = 1 um, seed 1 (benchmarks/fibre_mats.py)")
    fig.savefig(path, dpi=130)


def main() -> None:
    with open(os.path.join(DATA, "fibre_model.json")) as fh:
        curves(json.load(fh), os.path.join(FIGS, "fibre_mats_curves.png"))
    with open(os.path.join(DATA, "fibre_mats.json")) as fh:
        studies(json.load(fh), os.path.join(FIGS, "fibre_mats_studies.png"))
    print("wrote docs/figures/fibre_mats_curves.png, docs/figures/fibre_mats_studies.png")


if __name__ == "__main__":
    main()
