"""Figures written to files: stress-strain curves, damage maps, the crack extension angle."""
from __future__ import annotations

import numpy as np

__all__ = ["stress_strain_figure", "damage_stages_figure", "crack_angle_figure"]


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def stress_strain_figure(curves: dict, path: str, title: str = "stress-strain") -> str:
    """One plot of several curves (paper Fig. 13). ``curves``: label -> (strain [-], stress [Pa])."""
    plt = _plt()
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    for label, (e, s) in curves.items():
        for a in ax:
            a.plot(np.asarray(e) * 100, np.asarray(s) / 1e6, label=label)
    emax = max(float(np.asarray(e)[int(np.argmax(s))]) for e, s in curves.values())
    ax[1].set_xlim(0, 100 * 0.6 * emax)
    ax[1].set_title("linear part")
    for a in ax:
        a.set_xlabel("strain [%]")
        a.set_ylabel("stress [MPa]")
        a.grid(alpha=0.3)
    ax[0].set_title(title)
    ax[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def damage_stages_figure(positions, snapshots, labels, path: str, curve=None, marks=None,
                         title: str = "") -> str:
    """Damage maps (x-y, colour = damage) at the given snapshots (paper Figs. 14-15), + the curve (Fig. 16)."""
    plt = _plt()
    n = len(snapshots)
    fig, ax = plt.subplots(1, n + (curve is not None), figsize=(3.2 * (n + (curve is not None)), 3.2))
    x = np.asarray(positions) * 1e6
    for k, (dmg, lab) in enumerate(zip(snapshots, labels)):
        order = np.argsort(dmg)
        sc = ax[k].scatter(x[order, 0], x[order, 1], c=np.asarray(dmg)[order], s=0.3, cmap="jet", vmin=0, vmax=1)
        ax[k].set_aspect("equal")
        ax[k].set_title(lab, fontsize=9)
        ax[k].set_xticks([])
        ax[k].set_yticks([])
    fig.colorbar(sc, ax=ax[n - 1], fraction=0.046, label="damage")
    if curve is not None:
        e, s = curve
        a = ax[n]
        a.plot(np.asarray(e) * 100, np.asarray(s) / 1e6, "k-")
        for (em, sm), lab in zip(marks or [], "abcd"):
            a.plot(em * 100, sm / 1e6, "ro")
            a.annotate(lab, (em * 100, sm / 1e6), textcoords="offset points", xytext=(4, 4))
        a.set_xlabel("strain [%]")
        a.set_ylabel("stress [MPa]")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def crack_angle_figure(positions, damage, crack, theta0_deg, mts_deg, path: str, threshold: float = 0.4,
                       title: str = "") -> str:
    """The crack angle sketch (paper Fig. 17): damaged points, the pre-crack, the measured and MTS directions."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(4.5, 4.5))
    x = np.asarray(positions) * 1e6
    d = np.asarray(damage) > threshold
    ax.scatter(x[~d, 0], x[~d, 1], s=0.1, c="0.85")
    ax.scatter(x[d, 0], x[d, 1], s=0.6, c="r", label=f"damage > {threshold}")
    p0, p1 = np.asarray(crack.p0) * 1e6, np.asarray(crack.p1) * 1e6
    ax.plot([p0[0], p1[0]], [p0[1], p1[1]], "k-", lw=2, label="pre-crack")
    u = (p1 - p0) / np.linalg.norm(p1 - p0)
    L = 0.6 * np.linalg.norm(p1 - p0)
    for ang, style, lab in ((theta0_deg, "b-", "measured" if theta0_deg is None else f"measured {theta0_deg:.0f} deg"),
                            (mts_deg, "g--", f"MTS {mts_deg:.0f} deg")):
        if ang is None:
            continue
        for tip, out in ((p1, u), (p0, -u)):
            t = np.radians(ang)
            r = np.array([out[0] * np.cos(t) - out[1] * np.sin(t), out[0] * np.sin(t) + out[1] * np.cos(t)])
            ax.plot([tip[0], tip[0] + L * r[0]], [tip[1], tip[1] + L * r[1]], style, lw=1.5,
                    label=lab if tip is p1 else None)
    ax.set_aspect("equal")
    ax.set_xlabel("x [um]")
    ax.set_ylabel("y [um]")
    ax.legend(fontsize=7, loc="lower left")
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
