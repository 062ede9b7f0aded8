"""The MD fibre's stress-strain curve as the bond law of the fibre truss (:class:`pdnet.law.Tabulated`).

mdparams gives the fibre's nominal curve ``sigma(eps)`` (``FibreParameters.curve``, F over the
zero-strain area) to complete separation. :func:`md_fibre_law` turns it into the dimensionless law
``phi(s)`` of the truss' bonds (``f = c phi V_j``, ``c`` the micromodulus of the fibre's E), so that
one free fibre pulled quasi-statically follows the MD curve to its peak, and one break of it
dissipates G0 per unit area:

* **To the peak** the bond stretch is the fibre strain: ``phi = sigma / E`` on the curve's grid.
  A bond law must start at the origin, and the MD curve does not (its elastic line meets zero strain
  at about 9 MPa, a response to the MD strain rate): the law follows the line ``E s`` from the origin
  until it meets the curve, then the curve. The rising part is made monotone (running maximum), so
  the fibre cannot localise before the peak.
* **After the peak** the MD box (length L0) softens as a whole, but one gap of the truss (a station
  spacing h) localises: the crack band method. The curve after the peak is split into its elastic
  part ``(sigma - sigma_p)/E`` and the rest, the inelastic strain ``eps_in``; the bond takes the
  elastic part as it is and the inelastic part scaled by ``l / h``:
  ``s = eps_p + (sigma - sigma_p)/E + (eps_in - eps_in,p) l / h``, with the softening length ``l``
  chosen so that a break dissipates G0: with plastic unloading (slope E) the bond of the broken gap
  dissipates ``h [int_peak sigma ds + sigma_p^2 / 2E] = l int_peak sigma d eps_in`` per unit area
  while every other gap unloads elastically, so ``l = G0 / int_peak sigma d eps_in``. The law ends
  (the bond breaks) at the separation strain, its last node at zero force.
* **Where h cannot carry it**: the stretch must rise along the softening branch, which needs
  ``h < l`` wherever the curve falls steeply. A gap that stores more than G0 at the peak,
  ``h sigma_p^2 / 2E > G0``, cannot dissipate only G0 at all. There a segment that would snap back
  is made vertical (the force drops at constant stretch, the least energy a bond law can spend), and
  ``MDFibreLaw.break_energy`` says what a break then dissipates.

Unloading is plastic (back along the initial slope, a permanent stretch): the MD fibre's yield and
its post-peak drawing are chain slip and pull-out of a glassy polymer. They leave the chains
displaced, and the separated halves of the MD fibre stay longer than the start. A damaged-elastic
bond would spring back to its original length instead.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .law import Tabulated

__all__ = ["MDFibreLaw", "md_fibre_law", "md_curve_si"]


def md_curve_si(params):
    """(strain, nominal stress [Pa], band [Pa]) of mdparams' ``FibreParameters.curve``; refused with the
    reason when the result has none or it is in reduced units."""
    from .units import to_si
    curve = getattr(params, "curve", None)
    if curve is None:
        raise ValueError("the MD result has no stress-strain curve (FibreParameters.curve): "
                         "re-run mdparams analyze on the LAMMPS log and dump")
    try:
        f = to_si(1.0, curve.unit)
    except ValueError:
        raise ValueError(f"the MD curve's stress is in {curve.unit!r}: give LJ scales") from None
    e, s, b = curve.arrays()
    return e, s * f, b * f


@dataclass(frozen=True)
class MDFibreLaw:
    """The law of the fibre truss' bonds derived from the MD curve (SI), and what it was derived from.

    Attributes
    ----------
    law : Tabulated
        ``phi(s)`` with plastic unloading, its break at the separation strain.
    E, G0 : float
        The fibre's modulus [Pa] (the law's initial slope is 1: ``c`` carries E) and G0 [J/m^2].
    spacing : float
        The station spacing h [m] the softening branch is scaled to.
    softening_length : float
        ``l = G0 / int sigma d eps_in`` over the softening branch [m].
    peak_stress, strain_at_peak : float
        The curve's peak [Pa] and its strain.
    strain_separation : float
        The MD separation strain (the end of the curve used).
    break_energy : float
        What one gap's bonds dissipate from the peak to their break, per unit area, for a fibre whose
        section carries the curve [J/m^2]: G0 where ``snapped`` is False.
    snapped : bool
        True when the spacing is too coarse for G0 (some softening segments made vertical).
    meet_strain : float
        Where the line ``E s`` from the origin meets the MD curve.
    """

    law: Tabulated
    E: float
    G0: float
    spacing: float
    softening_length: float
    peak_stress: float
    strain_at_peak: float
    strain_separation: float
    break_energy: float
    snapped: bool
    meet_strain: float

    def scaled(self, k: float) -> Tabulated:
        """The law with its strains and phi multiplied by ``k`` (the same initial slope; strength and
        every strain k times): a section's strength level of the weakest-link scatter."""
        return Tabulated(tuple(k * x for x in self.law.strain), tuple(k * y for y in self.law.phi), "plastic")


def md_fibre_law(strain, stress, *, E: float, G0: float, spacing: float, strain_separation: float) -> MDFibreLaw:
    """Derive the truss' bond law from the MD nominal curve (see the module's docstring).

    Parameters
    ----------
    strain, stress : array_like
        The MD nominal curve (:func:`md_curve_si`), strain from 0 on a grid, stress [Pa].
    E : float
        The fibre's Young's modulus [Pa] (the truss' c is derived from it).
    G0 : float
        The MD fibre's energy release rate [J/m^2].
    spacing : float
        Station spacing h of the truss [m].
    strain_separation : float
        The MD separation strain: the law ends there (phi = 0).
    """
    e = np.asarray(strain, dtype=float)
    sig = np.asarray(stress, dtype=float)
    for name, v in (("E", E), ("G0", G0), ("spacing", spacing), ("strain_separation", strain_separation)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ValueError(f"md_fibre_law: {name} must be a positive finite number, got {v!r}")
    if e.shape != sig.shape or e.ndim != 1 or e.size < 4 or e[0] != 0.0 or np.any(np.diff(e) <= 0):
        raise ValueError("md_fibre_law: strain and stress must be one curve, strain rising from 0")
    if not e[-1] >= strain_separation:
        raise ValueError(f"md_fibre_law: the curve ends at strain {e[-1]:.4g}, before the separation "
                         f"strain {strain_separation:.4g}")
    m = e <= strain_separation
    e, sig = e[m], sig[m]
    kp = int(np.argmax(sig))
    if kp == 0 or kp >= e.size - 2:
        raise ValueError("md_fibre_law: the curve has no peak before separation")
    sp, ep = float(sig[kp]), float(e[kp])

    # rising part: the line E s from the origin to where it meets the curve, then the curve (monotone)
    gap = sig[:kp + 1] - E * e[:kp + 1]
    above = np.nonzero(gap[1:] > 0)[0]
    if above.size:
        k = int(above[-1]) + 1                   # the last grid point still above the line
        if k >= kp:
            raise ValueError("md_fibre_law: the curve stays above the line E eps up to its peak: "
                             "E is too low for this curve")
        t = gap[k] / (gap[k] - gap[k + 1])
        em = float(e[k] + t * (e[k + 1] - e[k]))
        rise_e = np.concatenate([[0.0, em], e[k + 1:kp + 1]])
        rise_s = np.concatenate([[0.0, E * em], np.maximum.accumulate(sig[k + 1:kp + 1])])
    else:                                        # the curve is below E eps from the start
        em = 0.0
        rise_e = e[:kp + 1]
        rise_s = np.maximum.accumulate(np.maximum(sig[:kp + 1], 0.0))
        rise_s[0] = 0.0

    # softening part: the elastic part as it is, the inelastic part scaled by l / h
    post_e = e[kp:].copy()
    post_s = np.maximum(sig[kp:], 0.0)
    post_s[-1] = 0.0                             # the break: no force at separation
    ein = post_e - post_s / E
    dein = np.diff(ein)
    J = float(np.sum(0.5 * (post_s[1:] + post_s[:-1]) * dein))
    if not J > 0:
        raise ValueError("md_fibre_law: the curve does no inelastic work after its peak")
    ell = G0 / J
    h = float(spacing)
    ds = np.diff(post_s) / E + dein * ell / h
    snapped = bool(np.any(ds <= 0))
    tiny = 1e-9 * max(ep, 1e-12)
    ds = np.maximum(ds, tiny)                    # a snap-back made vertical (as near as a table allows)
    post_stretch = ep + np.concatenate([[0.0], np.cumsum(ds)])

    strain_nodes = np.concatenate([rise_e, post_stretch[1:]])
    phi_nodes = np.concatenate([rise_s, post_s[1:]]) / E
    law = Tabulated(tuple(strain_nodes.tolist()), tuple(phi_nodes.tolist()), "plastic")
    # what one gap dissipates from the peak: h [int_peak sigma ds + sigma_p^2 / 2E]
    s_post = post_stretch
    work_post = float(np.sum(0.5 * (post_s[1:] + post_s[:-1]) * np.diff(s_post)))
    g_break = h * (work_post + sp * sp / (2.0 * E))
    return MDFibreLaw(law=law, E=float(E), G0=float(G0), spacing=h, softening_length=ell, peak_stress=sp,
                      strain_at_peak=ep, strain_separation=float(strain_separation), break_energy=g_break,
                      snapped=snapped, meet_strain=em)


def bond_dissipation(sim) -> float:
    """The energy the bonds of a simulation with tabulated laws have dissipated [J].

    From each bond's largest stretch (``Simulation.bond_max_stretch``): a broken bond dissipated the
    work of its law to the break, ``c r0 V_i V_j int phi ds``; an intact bond of plastic law the work
    to its largest stretch less the elastic energy it could give back, ``phi(s_max)^2 / 2 k0``; of
    damage law, less ``phi(s_max) s_max / 2``; a brittle bond nothing. Each physical bond is counted
    once (half of each directed copy).
    """
    from . import kernels as K
    from .units import KERNEL_UNITS as KU
    smax = sim.bond_max_stretch
    if smax is None:
        raise ValueError("bond_dissipation: the simulation has no tabulated bond law")
    laws = sim.material.laws()
    fam_of_row = np.arange(len(sim.ctab)) if sim.bond_table is None else sim.bond_table.family
    code0 = sim._codes0
    alive = sim.bonds.alive
    rows = sim.bonds.rows()
    j = sim.bonds.indices.astype(np.int64)
    r0 = np.linalg.norm(sim.x0[j] - sim.x0[rows], axis=1)
    weight = 0.5 * sim.ctab[code0] * r0 * sim.vol[rows] * sim.vol[j]
    total = 0.0
    for r in np.unique(code0[code0 > 0]):
        law = laws[int(fam_of_row[r])]
        if not isinstance(law, Tabulated):
            continue
        sel = code0 == r
        broken = sel & (alive == 0)
        total += law.energy(law.break_stretch) * float(weight[broken].sum())
        live = sel & (alive != 0)
        sm = np.maximum(smax[live], 0.0)
        env = law.envelope(sm)
        work = np.array([law.energy(x) for x in sm]) if sm.size < 64 else _energies(law, sm)
        back = env * env / (2.0 * law.initial_slope) if law.unloading == "plastic" else 0.5 * env * sm
        total += float(np.dot(weight[live], work - back))
    return total * KU.energy


def _energies(law: Tabulated, s):
    """``law.energy`` of many stretches at once (the cumulative trapezoid of the nodes, interpolated)."""
    st = np.asarray(law.strain)
    ph = np.asarray(law.phi)
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (ph[1:] + ph[:-1]) * np.diff(st))])
    s = np.minimum(np.asarray(s, float), st[-1])
    k = np.clip(np.searchsorted(st, s, side="right") - 1, 0, st.size - 2)
    env = np.interp(s, st, ph)
    return cum[k] + 0.5 * (ph[k] + env) * (s - st[k])
