"""Fibre-resolved mats: every fibre a slender PD truss with its own E, strength and G0.

The paper's networks (:mod:`pdnet.scenes.networks`) are point clouds bonded as a 3D continuum: the
mat's stiffness and strength are those of the cloud, not of its fibres. Here each fibre is a
discretised beam whose axial stiffness, bending stiffness, strength and fracture energy are the
fibre's, and fibres that touch are joined by junction bonds of their own family. The mat's
properties then follow from the fibre's and from the network's geometry (``docs/fibre_model.md``
derives every constant and lists the checks against closed forms).

The fibre lattice
-----------------
A fibre of diameter ``d`` is three *strands* of points at the radius ``rho`` from its axis
(120 degrees apart), in *stations* of spacing ``h`` along the axis; each point stands for a third
of a slice, ``V = A h / 3`` (``A = pi d^2/4``). Bonds (one family, ``"fibre"``): along each
strand to the next station, the three sides of each station's triangle, and the six diagonals
between the strands of neighbouring stations, so the fibre is a rigid space truss (one line of
points with central bonds has no bending stiffness, and a network of such fibres is a mechanism).
Its horizon along the fibre is ``h``: each bond spans one station.

Constants (derived in :class:`FibreLattice`, not tuned): in uniform axial strain the truss deforms
affinely (its section contracts freely), which gives ``E A`` per unit ``c`` in closed form over one
station: ``c`` makes it ``E_f A``. ``rho`` is set so that the truss' affine bending stiffness is
``E_f pi d^4/64`` (three points at ``d/sqrt 8`` have exactly the second moment of the disc; the
diagonals, which also carry axial load, move it out by 10-20 %). The axial bonds are the most
stretched in tension, so the fibre breaks when they reach ``s0 = sigma_f / E_f``: its strength is
``sigma_f``. Breaking the bonds that cross one section dissipates their energy at ``s0``, so one
fibre break costs ``G_h A`` with ``G_h`` proportional to ``h``: the spacing at which ``G_h = G0``
is the fibre's derived horizon (``FibreLattice.derived_spacing``, of the order of
``E_f G0 / sigma_f^2``). A mat that cannot afford it uses a larger ``h``, and every fibre break then
dissipates ``G_h / G0`` times the fibre's energy (``MatInfo`` reports it).

Coordinates as in :mod:`pdnet.scenes.networks`: x across the mat (width 2W), y the load
direction (length 2L), z through the thickness t; the box is ``[0, 2W] x [0, 2L] x [0, t]``. SI.
"""
from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq
from scipy.spatial import cKDTree

from ..body import Body
from ..bonds import Bonds, csr_from_pairs
from ..material import BondFamily, Families
from .networks import _positive

__all__ = ["FibreProperties", "FibreLattice", "FibreMat", "MatInfo", "fibre_mat", "single_fibre",
           "ARRANGEMENTS"]

#: the mat arrangements of :func:`fibre_mat`
ARRANGEMENTS = ("random3d", "random2d", "aligned")

_STRANDS = 3
_ANGLES = 2.0 * math.pi * np.arange(_STRANDS) / _STRANDS


@dataclass(frozen=True)
class FibreProperties:
    """What a single fibre is, from MD or measured (SI).

    Parameters
    ----------
    E : Young's modulus along the fibre [Pa]
    strength : tensile strength sigma_f, the peak stress [Pa]
    G0 : critical energy release rate [J/m^2]
    density : [kg/m^3]
    source : where the numbers come from (recorded in reports)
    """

    E: float
    strength: float
    G0: float
    density: float = 1250.0
    source: str = "given"

    def __post_init__(self):
        for name in ("E", "strength", "G0", "density"):
            object.__setattr__(self, name, _positive(f"FibreProperties.{name}", getattr(self, name)))
        if self.strength >= self.E:
            raise ValueError(f"FibreProperties: strength {self.strength:.4g} Pa must be below E {self.E:.4g} Pa "
                             "(a failure strain above 100 %)")

    @property
    def failure_strain(self) -> float:
        """sigma_f / E_f: the strain at which a linear brittle fibre breaks [-]."""
        return self.strength / self.E

    @property
    def wave_speed(self) -> float:
        """sqrt(E_f / rho) [m/s], the bar wave speed."""
        return math.sqrt(self.E / self.density)

    @classmethod
    def from_md(cls, params, density: float = 1250.0) -> "FibreProperties":
        """From mdparams' :class:`FibreParameters` (E, peak stress sigma_f and G0, converted to SI).

        Refused with the quantity's name when the run does not define it (a run in LJ units without
        scales, a fibre that never peaked or never separated).
        """
        from ..units import to_si
        vals = {}
        for key, name in (("E", "E"), ("peak_stress", "strength"), ("G0", "G0")):
            q = getattr(params, key)
            if q.value is None:
                raise ValueError(f"the MD fibre has no {key} ({q}): the fibre model needs E, peak_stress and G0")
            try:
                vals[name] = to_si(q.value, q.unit)
            except ValueError as exc:
                raise ValueError(f"the MD fibre's {key} is in {q.unit!r} ({exc}); give LJ scales") from None
        return cls(**vals, density=density, source=f"MD ({params.details.get('log', 'FibreParameters')})")


def _station_bonds(rho: float, h: float):
    """The bonds of one station of the truss: (d_station, strand_a, strand_b) triples and their vectors.

    Local frame: fibre axis z, strand s at rho (cos a_s, sin a_s). Every bond of an infinite fibre is
    one of these, shifted by a whole number of stations.
    """
    pts = np.column_stack([rho * np.cos(_ANGLES), rho * np.sin(_ANGLES), np.zeros(_STRANDS)])
    pattern = []
    for s in range(_STRANDS):
        pattern.append((1, s, s))                     # along the strand
        for t in range(_STRANDS):
            if t > s:
                pattern.append((0, s, t))             # side of the station's triangle
            if t != s:
                pattern.append((1, s, t))             # diagonal to the next station
    vec = np.array([pts[b] - pts[a] + np.array([0.0, 0.0, k * h]) for k, a, b in pattern])
    mid = np.array([0.5 * (pts[a] + pts[b]) for _, a, b in pattern])
    return pattern, vec, mid


@dataclass(frozen=True)
class FibreLattice:
    """The truss of one fibre and its derived constants (see the module docstring).

    Parameters
    ----------
    fibre : FibreProperties
    diameter : fibre diameter d [m]
    spacing : station spacing h along the fibre [m] (its horizon); default ``derived_spacing``
    curve : (strain, nominal stress [Pa], separation strain) of the MD fibre, optional: the fibre,
        tie and junction bonds then follow the law derived from it (:func:`pdnet.fibre_law.md_fibre_law`,
        plastic, regularised with h) instead of the linear-brittle law; ``law`` holds it

    Attributes (derived)
    ----------
    area : A = pi d^2/4 [m^2]; volume : V = A h / 3 per point [m^3]; rho : strand radius [m]
    c : micromodulus [N/m^6]; s0 : critical stretch = sigma_f / E_f
    EA, EI : the truss' affine axial and bending stiffness [N], [N m^2] (targets E_f A, E_f pi d^4/64)
    G_break : energy per unit area of breaking every bond across a section [J/m^2]
    """

    fibre: FibreProperties
    diameter: float
    spacing: float | None = None
    tie_stiffness: float = 0.1
    curve: tuple | None = field(default=None, compare=False, repr=False)
    law: object = field(init=False, default=None, compare=False, repr=False)
    rho: float = field(init=False)
    c: float = field(init=False)
    EA: float = field(init=False)
    EI: float = field(init=False)
    G_break: float = field(init=False)

    def __post_init__(self):
        d = _positive("diameter", self.diameter)
        object.__setattr__(self, "diameter", d)
        beta = _positive("tie_stiffness", self.tie_stiffness)
        if beta > 1:
            raise ValueError(f"tie_stiffness must be in (0, 1], got {beta}")
        h = self.derived_spacing_for(self.fibre, d, beta) if self.spacing is None \
            else _positive("spacing", self.spacing)
        if not math.isfinite(h):
            raise ValueError(f"no station spacing makes a fibre of d = {d:.3g} m dissipate G0 = {self.fibre.G0:.3g} "
                             "J/m^2 per break (its ties alone dissipate more): give the spacing")
        object.__setattr__(self, "spacing", h)
        rho, c, EA, EI, G = self._derive(self.fibre, d, h, beta)
        if self.curve is not None:
            from ..fibre_law import md_fibre_law
            e, sig, e_sep = self.curve
            law = md_fibre_law(e, sig, E=self.fibre.E, G0=self.fibre.G0, spacing=h, strain_separation=e_sep)
            object.__setattr__(self, "law", law)
            G = law.break_energy         # the strands' estimate (the module docstring of pdnet.fibre_law)
        for k, v in (("rho", rho), ("c", c), ("EA", EA), ("EI", EI), ("G_break", G)):
            object.__setattr__(self, k, v)

    @property
    def area(self) -> float:
        return math.pi * self.diameter**2 / 4.0

    @property
    def volume(self) -> float:
        return self.area * self.spacing / _STRANDS

    @property
    def s0(self) -> float:
        return self.fibre.failure_strain

    @property
    def I(self) -> float:
        """pi d^4 / 64 [m^4]."""
        return math.pi * self.diameter**4 / 64.0

    @staticmethod
    def _forms(rho, h, beta):
        """Per unit c V^2: affine axial (with free lateral contraction) and bending stiffness, break energy."""
        pattern, vec, mid = _station_bonds(rho, h)
        tie = np.array([not (k == 1 and a == b) for k, a, b in pattern])
        L = np.linalg.norm(vec, axis=1)
        Lw = L * np.where(tie, beta, 1.0)          # each bond's c over the fibre family's
        n = vec / L[:, None]
        nz2 = n[:, 2] ** 2
        nt2 = 1.0 - nz2
        # energy per unit length of 1/2 c s^2 L V^2, s = nz^2 eps + nt^2 eps_t (uniform axial strain eps,
        # lateral eps_t minimised) -> EA = (Qee - Qet^2/Qtt)/h
        qee, qet, qtt = (Lw * nz2 * nz2).sum(), (Lw * nz2 * nt2).sum(), (Lw * nt2 * nt2).sum()
        ea = (qee - qet**2 / qtt) / h
        # bending about x with curvature k: s = nz^2 k y_mid -> EI = sum L nz^4 y_mid^2 / h
        # (the same about any axis: the pattern has 3-fold symmetry)
        ei = (Lw * nz2 * nz2 * mid[:, 1] ** 2).sum() / h
        # bonds across a section between stations: those with d_station = 1, each at s0 when it breaks
        cross = np.array([k == 1 for k, _, _ in pattern])
        return ea, ei, 0.5 * Lw[cross].sum()

    @classmethod
    def _derive(cls, fibre, d, h, beta):
        A = math.pi * d * d / 4.0
        target = d * d / 16.0                              # I/A of the disc

        def ratio(r):
            ea, ei, _ = cls._forms(r, h, beta)
            return ei / ea - target
        rho = brentq(ratio, 0.05 * d, 2.0 * d, xtol=1e-12 * d)
        ea1, ei1, g1 = cls._forms(rho, h, beta)
        V = A * h / _STRANDS
        c = fibre.E * A / (ea1 * V * V)
        return rho, c, c * V * V * ea1, c * V * V * ei1, c * V * V * fibre.failure_strain**2 * g1 / A

    @classmethod
    def derived_spacing_for(cls, fibre: FibreProperties, diameter: float, tie_stiffness: float = 0.1) -> float:
        """The spacing h at which breaking a section dissipates exactly G0 (the fibre's own horizon).

        ``nan`` when no spacing can: the ties across a section dissipate more than G0 by themselves
        as h -> 0 (a fibre much thicker than E_f G0 / sigma_f^2, see ``docs/fibre_model.md``).
        """
        d = _positive("diameter", diameter)
        g = lambda h: cls._derive(fibre, d, h, tie_stiffness)[4] - fibre.G0
        lo, hi = 1e-3 * d, 1e3 * d
        if g(lo) > 0:
            return float("nan")
        return brentq(g, lo, hi, xtol=1e-10 * d)

    @property
    def derived_spacing(self) -> float:
        return self.derived_spacing_for(self.fibre, self.diameter, self.tie_stiffness)

    def families(self, junction_stiffness: float = 1.0, junction_strength: float = 1.0,
                 strength_scatter: float = 0.0) -> Families:
        """The bond families: tie (the diagonals, c x tie_stiffness), the unbreakable "held" copies of
        fibre and tie bonds (bonds at the grips; every side of a station's triangle), junction (c x junction_stiffness, s0 x junction_strength), and the fibre bonds along
        the strands in ``STRENGTH_LEVELS`` levels of critical stretch ``s0 (1 + strength_scatter u)``,
        u evenly spaced in [-1, 1] (the weakest-link scatter of :func:`fibre_mat`)."""
        k = _positive("junction_stiffness", junction_stiffness)
        s = _positive("junction_strength", junction_strength)
        ct = self.tie_stiffness * self.c
        if self.law is None:
            fams = [BondFamily("tie", ct, self.s0), BondFamily("held fibre", self.c, math.inf),
                    BondFamily("held tie", ct, math.inf), BondFamily("junction", k * self.c, s * self.s0)]
            for lev, u in enumerate(np.linspace(-1.0, 1.0, STRENGTH_LEVELS)):
                fams.append(BondFamily(f"fibre {lev}", self.c, self.s0 * (1.0 + strength_scatter * u)))
            return Families(tuple(fams), density=self.fibre.density, wave_speed=self.fibre.wave_speed)
        # the MD law: ties and junctions follow it too (the fibre's own material), held bonds stay linear
        fams = [BondFamily("tie", ct, law=self.law.law), BondFamily("held fibre", self.c, math.inf),
                BondFamily("held tie", ct, math.inf), BondFamily("junction", k * self.c, law=self.law.scaled(s))]
        for lev, u in enumerate(np.linspace(-1.0, 1.0, STRENGTH_LEVELS)):
            fams.append(BondFamily(f"fibre {lev}", self.c, law=self.law.scaled(1.0 + strength_scatter * u)))
        return Families(tuple(fams), density=self.fibre.density, wave_speed=self.fibre.wave_speed)


# bond codes (family row + 1, see pdnet.kernels); the fibre bonds take FIBRE + level
TIE, GRIP_FIBRE, GRIP_TIE, JUNCTION, FIBRE = 1, 2, 3, 4, 5
STRENGTH_LEVELS = 16
_FAMILY_NAMES = {TIE: "tie", GRIP_FIBRE: "held fibre", GRIP_TIE: "held tie", JUNCTION: "junction", FIBRE: "fibre"}


@dataclass
class MatInfo:
    """What :func:`fibre_mat` built (SI).

    Attributes
    ----------
    arrangement, seed, box (2W, 2L, t) [m], diameter [m], spacing h [m]
    n_fibres, n_points, n_bonds (physical bonds, by family in ``bonds_by_family``)
    phi_target, phi : the solid volume fraction asked for and realised (the union of the fibres:
        material at crossings counted once, estimated by ``phi_samples`` random points, +- ``phi_error``)
    phi_fibres : ``A sum(lengths) / box volume``, the load-bearing fibre volume (the shared volume twice)
    overlap : the fraction of the fibres' volume that lies inside another fibre (where fibres of one
        layer cross); the points keep their full volume there, so the mass counts it twice.
        phi is the union: ``A sum(lengths) / box volume / (1 + overlap / (2 - overlap))``
    crossings_per_fibre : junctions per fibre (each crossing within d (1 + tolerance) is one)
    mean_free_segment : the mean length of fibre between consecutive junctions [m]
    directions : (n_fibres, 3) unit vectors; lengths : (n_fibres,) [m] (for the affine modulus)
    G_break_over_G0 : what one fibre break dissipates, over G0 A
    """

    arrangement: str
    seed: int | None
    box: tuple
    diameter: float
    spacing: float
    n_fibres: int
    n_points: int
    n_bonds: int
    bonds_by_family: dict
    phi_target: float
    phi: float
    phi_fibres: float
    phi_error: float
    phi_samples: int
    overlap: float
    crossings_per_fibre: float
    mean_free_segment: float
    directions: np.ndarray
    lengths: np.ndarray
    G_break_over_G0: float
    junction_tolerance: float

    def summary(self) -> str:
        return (f"{self.arrangement} fibre mat: {self.n_fibres} fibres of d = {self.diameter * 1e6:.3g} um "
                f"(h = {self.spacing * 1e6:.3g} um), {self.n_points} points, {self.n_bonds} bonds "
                f"({', '.join(f'{k} {v}' for k, v in self.bonds_by_family.items())}); "
                f"phi = {self.phi:.3f} +- {self.phi_error:.3f} (target {self.phi_target:.3f}; the fibres' own "
                f"volume {self.phi_fibres:.3f}), overlap "
                f"{100 * self.overlap:.1f} % of the fibre volume; {self.crossings_per_fibre:.2f} junctions per "
                f"fibre, mean free segment {self.mean_free_segment * 1e6:.3g} um; a fibre break dissipates "
                f"{self.G_break_over_G0:.3g} x G0 A")

    def to_dict(self) -> dict:
        out = {k: v for k, v in self.__dict__.items() if k not in ("directions", "lengths")}
        out["box"] = list(self.box)
        return out


@dataclass
class FibreMat:
    """A fibre-resolved mat: run it with ``Simulation(mat.body, mat.material, ..., bonds=mat.bonds)``."""

    body: Body
    bonds: Bonds
    material: Families
    lattice: FibreLattice
    info: MatInfo
    fibre_of_point: np.ndarray

    def affine_modulus(self, axis: int = 1, plane_stress: bool = True) -> float:
        """E along ``axis`` of the affine (Cox) network of these fibres: phi_fibres E_f / S_aaaa [Pa].

        ``phi_fibres`` is the fibres' own volume fraction ``A sum(l) / V``: where two fibres of one
        layer cross, both keep their whole section through the crossing, so the shared volume,
        counted once in ``phi``, carries load twice.

        The affine stiffness ``C_ijkl = phi E_f <n_i n_j n_k n_l>`` (fibre directions weighted by
        length) is inverted under uniaxial stress (every other stress zero): ``phi E_f / 3`` for
        isotropic in-plane fibres, ``phi E_f / 6`` for isotropic 3D fibres, ``phi E_f`` along
        aligned ones. With ``plane_stress`` and (nearly) in-plane fibres the through-thickness
        components, which such fibres cannot carry, are left out.
        """
        return affine_modulus(self.info.directions, self.info.lengths, self.info.phi_fibres * self.lattice.fibre.E,
                              axis, plane_stress)


_VOIGT = ((0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1))


def affine_modulus(directions, lengths, phi_E, axis: int = 1, plane_stress: bool = True) -> float:
    """The affine (Cox) Young's modulus along ``axis`` of fibres with these directions (see FibreMat)."""
    n = np.asarray(directions, dtype=float)
    w = np.asarray(lengths, dtype=float)
    w = w / w.sum()
    C = np.zeros((6, 6))
    for a, (i, j) in enumerate(_VOIGT):
        for b, (k, l) in enumerate(_VOIGT):
            C[a, b] = np.sum(w * n[:, i] * n[:, j] * n[:, k] * n[:, l])
    keep = [0, 1, 5] if plane_stress and C[2, 2] < 1e-3 * C[axis, axis] else list(range(6))
    Cr = C[np.ix_(keep, keep)]
    S = np.linalg.pinv(Cr, rcond=1e-10)
    a = keep.index(axis)
    return float(phi_E / S[a, a])


# ---- geometry ----------------------------------------------------------------------------------------

def _clip(p, u, box):
    """The chord of the line p + t u inside the box [0, box]: (start, end) or None."""
    lo, hi = -np.inf, np.inf
    for k in range(3):
        if abs(u[k]) < 1e-15:
            if not (0.0 <= p[k] <= box[k]):
                return None
            continue
        t0, t1 = (0.0 - p[k]) / u[k], (box[k] - p[k]) / u[k]
        lo, hi = max(lo, min(t0, t1)), min(hi, max(t0, t1))
    if hi - lo <= 0:
        return None
    return p + lo * u, p + hi * u


def _layers(t, d):
    """z of the fibre layers: touching layers (spacing d), centred in the thickness."""
    nl = max(1, int(math.floor(t / d + 1e-9)))
    return (t - nl * d) / 2.0 + d / 2.0 + d * np.arange(nl)


def _fibre_stream(arrangement, box, d, gen, spread):
    """An endless stream of fibres (start, end) of the arrangement, drawn from ``gen``."""
    layers = _layers(box[2], d)
    axis_cycle = 0
    while True:
        if arrangement == "random3d":
            # the paper's rule: a random point on a face to a random point on the opposite face,
            # the three face pairs in turn; kept d/2 inside the faces the fibre does not join
            a = axis_cycle % 3
            axis_cycle += 1
            inner = np.array([min(d / 2, b / 2) for b in box])
            p = inner + gen.uniform(0, 1, 3) * (box - 2 * inner)
            q = inner + gen.uniform(0, 1, 3) * (box - 2 * inner)
            p[a], q[a] = 0.0, box[a]
            yield p, q
            continue
        z = layers[gen.integers(layers.size)]
        if arrangement == "random2d":
            th = gen.uniform(0.0, math.pi)
        else:
            th = math.pi / 2 + math.radians(spread) * gen.standard_normal() if spread > 0 else math.pi / 2
        u = np.array([math.cos(th), math.sin(th), 0.0])
        p = np.array([gen.uniform(0, box[0]), gen.uniform(0, box[1]), z])
        chord = _clip(p, u, np.array([box[0], box[1], box[2]]))
        if chord is not None:
            yield chord


def _aligned_grid(box, d, phi):
    """Straight fibres along y on a grid of the layers (no two overlap): (starts, ends)."""
    layers = _layers(box[2], d)
    A = math.pi * d * d / 4
    nf = max(1, int(round(phi * box[0] * box[2] / A)))
    per = int(math.ceil(nf / layers.size))
    if box[0] / per < d:
        raise ValueError(f"aligned mat: {nf} fibres of d = {d:.3g} m do not fit side by side in "
                         f"{layers.size} layer(s) of width {box[0]:.3g} m (phi {phi} too high)")
    starts, ends = [], []
    for li, z in enumerate(layers):
        m = per if li < layers.size - 1 else nf - per * (layers.size - 1)
        xs = (np.arange(m) + 0.5 + 0.5 * (li % 2)) * box[0] / per
        xs = xs[xs < box[0]]
        for x in xs:
            starts.append([x, 0.0, z])
            ends.append([x, box[1], z])
    return np.array(starts), np.array(ends)


def _segment_distances(P, Q, i, j):
    """Closest distance of the segments P_i-Q_i and P_j-Q_j and the parameters (s, t) in [0, 1]."""
    d1 = Q[i] - P[i]
    d2 = Q[j] - P[j]
    r = P[i] - P[j]
    a = np.einsum("ij,ij->i", d1, d1)
    e = np.einsum("ij,ij->i", d2, d2)
    f = np.einsum("ij,ij->i", d2, r)
    c = np.einsum("ij,ij->i", d1, r)
    b = np.einsum("ij,ij->i", d1, d2)
    den = a * e - b * b
    s = np.where(den > 1e-12 * a * e, np.clip((b * f - c * e) / np.where(den > 0, den, 1), 0, 1), 0.0)
    t = (b * s + f) / e
    t_c = np.clip(t, 0, 1)
    s = np.where(t != t_c, np.clip((b * t_c - c) / a, 0, 1), s)
    t = t_c
    dist = np.linalg.norm(P[i] + s[:, None] * d1 - (P[j] + t[:, None] * d2), axis=1)
    return dist, s, t


def _crossings(P, Q, reach):
    """Pairs of fibres whose centre lines come within ``reach``: (i, j, s_i, t_j, distance)."""
    L = np.linalg.norm(Q - P, axis=1)
    mid = 0.5 * (P + Q)
    tree = cKDTree(mid)
    pairs = tree.query_pairs(0.5 * L.max() * 2 + reach, output_type="ndarray")
    if pairs.size == 0:
        return (np.zeros(0, np.int64),) * 2 + (np.zeros(0),) * 3
    i, j = pairs[:, 0], pairs[:, 1]
    near = np.linalg.norm(mid[i] - mid[j], axis=1) <= 0.5 * (L[i] + L[j]) + reach
    i, j = i[near], j[near]
    dist, s, t = _segment_distances(P, Q, i, j)
    keep = dist <= reach
    return i[keep], j[keep], s[keep], t[keep], dist[keep]


def _union_fraction(P, Q, d, box, gen, n_samples):
    """The solid fraction of the union of the fibres, its error, and the fraction of fibre volume shared.

    Sum of the fibres' volumes ``S = A sum l`` (exact) and, by Monte Carlo, the fraction ``m`` of the
    union covered by two or more fibres: the union is ``S / (1 + m)`` when no point is in three.
    """
    # the fibres as chains of spheres of radius d/2 every d/4 along the axis (a union within 1 %)
    L = np.linalg.norm(Q - P, axis=1)
    npts = np.maximum(2, np.ceil(L / (0.25 * d)).astype(np.int64) + 1)
    fid = np.repeat(np.arange(P.shape[0]), npts)
    start = np.repeat(np.cumsum(npts) - npts, npts)
    frac = (np.arange(fid.size) - start) / (npts[fid] - 1)
    axis_pts = P[fid] + frac[:, None] * (Q[fid] - P[fid])
    tree = cKDTree(axis_pts)
    x = gen.uniform(0, 1, (n_samples, 3)) * box
    hits = tree.query_ball_point(x, 0.5 * d)
    # a sample is inside when a sphere holds it, shared when the spheres holding it are of two fibres
    # or more (their fibre ids not all the same: min != max over its hits)
    counts = np.fromiter(map(len, hits), dtype=np.int64, count=n_samples)
    held = np.flatnonzero(counts)
    ids = fid[np.fromiter(itertools.chain.from_iterable(hits), dtype=np.int64, count=int(counts.sum()))]
    n_multi = 0
    if held.size:
        first = (np.cumsum(counts) - counts)[held]            # each held sample's run of hits in ids
        n_multi = int(np.count_nonzero(np.minimum.reduceat(ids, first) != np.maximum.reduceat(ids, first)))
    n_in = max(int(held.size), 1)
    m = n_multi / n_in
    S = math.pi * d * d / 4.0 * float(L.sum()) / float(np.prod(box))
    phi = S / (1.0 + m)
    err = phi * math.sqrt(max(m * (1 - m), 1.0 / n_in) / n_in)
    return float(phi), float(err), float(2.0 * m / (1.0 + m))


def _frame(u):
    """Two unit vectors perpendicular to u (and to each other)."""
    ref = np.array([0.0, 0.0, 1.0]) if abs(u[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    a = np.cross(u, ref)
    a /= np.linalg.norm(a)
    return a, np.cross(u, a)


def _discretise(P, Q, lattice, gen, weak_section=None):
    """Points of every fibre's truss, their fibre and station, and the intra-fibre bonds."""
    h0, rho = lattice.spacing, lattice.rho
    pts, fib, sta, pairs, kinds = [], [], [], [], []
    offset = 0
    first = np.zeros(P.shape[0], dtype=np.int64)
    nst = np.zeros(P.shape[0], dtype=np.int64)
    pattern, _, _ = _station_bonds(rho, h0)
    for f in range(P.shape[0]):
        seg = Q[f] - P[f]
        length = float(np.linalg.norm(seg))
        u = seg / length
        a1, a2 = _frame(u)
        n = max(2, int(round(length / h0)))
        s_pos = (np.arange(n) + 0.5) * (length / n)
        centre = P[f] + s_pos[:, None] * u
        ring = rho * (np.cos(_ANGLES)[:, None] * a1 + np.sin(_ANGLES)[:, None] * a2)
        p = (centre[:, None, :] + ring[None, :, :]).reshape(-1, 3)
        pts.append(p)
        fib.append(np.full(p.shape[0], f))
        sta.append(np.repeat(np.arange(n), _STRANDS))
        first[f], nst[f] = offset, n
        k = np.arange(n)
        level = gen.integers(0, STRENGTH_LEVELS, n)        # one strength level per station gap
        if weak_section is not None:
            level = 1 + gen.integers(0, STRENGTH_LEVELS - 1, n)
            level[weak_section] = 0
        for dk, sa, sb in pattern:
            kk = k[: n - dk]
            pairs.append(np.column_stack([offset + _STRANDS * kk + sa, offset + _STRANDS * (kk + dk) + sb]))
            # the sides of a station's triangle hold the section's shape and cross no section of
            # the fibre: they never break (a fibre breaks by a crack across it)
            kinds.append(np.full(kk.size, GRIP_TIE if dk == 0 else TIE, dtype=np.uint8) if not (dk == 1 and sa == sb)
                         else (FIBRE + level[kk]).astype(np.uint8))
        offset += p.shape[0]
    return (np.concatenate(pts), np.concatenate(fib), np.concatenate(sta), np.concatenate(pairs),
            np.concatenate(kinds), first, nst)


def _junction_pairs(first, nst, P, Q, ci, cj, si, tj, lattice):
    """Junction bonds: the 3 x 3 points of the two stations where fibres i and j come closest."""
    out = []
    for i, j, s, t in zip(ci, cj, si, tj):
        ki = min(int(s * nst[i]), nst[i] - 1)
        kj = min(int(t * nst[j]), nst[j] - 1)
        a = first[i] + _STRANDS * ki + np.arange(_STRANDS)
        b = first[j] + _STRANDS * kj + np.arange(_STRANDS)
        out.append(np.column_stack([np.repeat(a, _STRANDS), np.tile(b, _STRANDS)]))
    return np.concatenate(out) if out else np.zeros((0, 2), dtype=np.int64)


def _assemble(P, Q, lattice, *, box, arrangement, seed, phi_target, junction_tolerance, junction_stiffness,
              junction_strength, grips, unbreakable_grips, cracks, gen, phi_samples, strength_scatter,
              weak_section=None):
    pts, fib, sta, intra, kinds, first, nst = _discretise(P, Q, lattice, gen, weak_section)
    d = lattice.diameter
    ci, cj, si, tj, _ = _crossings(P, Q, d * (1.0 + junction_tolerance))
    junc = _junction_pairs(first, nst, P, Q, ci, cj, si, tj, lattice)
    if junc.size:
        # junction bonds shorter than rho/2 would set the time step: the two stations' other bonds hold
        lj = np.linalg.norm(pts[junc[:, 0]] - pts[junc[:, 1]], axis=1)
        junc = junc[lj >= 0.5 * lattice.rho]
    pairs = np.concatenate([intra, junc]).astype(np.int64)
    fam = np.concatenate([kinds, np.full(junc.shape[0], JUNCTION, dtype=np.uint8)])
    body = Body(pts, np.full(pts.shape[0], lattice.volume))
    for crack in cracks:
        body.cracks.append(crack)
    if cracks:
        keep = np.ones(pairs.shape[0], dtype=bool)
        for crack in cracks:
            cut = crack.cuts(pts[pairs[:, 0]], pts[pairs[:, 1]])
            if not cut.any():
                raise ValueError(f"the pre-crack {crack} cuts no bond of the mat")
            keep &= ~cut
        pairs, fam = pairs[keep], fam[keep]
    if grips is not None:
        axis, width = grips
        y = pts[:, axis]
        lo, hi = 0.0, box[axis]
        bottom = body.add_group("bottom", y <= lo + width)
        top = body.add_group("top", y >= hi - width)
        if bottom.size == 0 or top.size == 0:
            raise ValueError(f"grip width {width:.3g} m holds no point at one end of the mat")
        if unbreakable_grips:
            # bonds in a grip or within one station of it never break (the grips must not fail first)
            near = (y <= lo + width + lattice.spacing) | (y >= hi - width - lattice.spacing)
            held = near[pairs[:, 0]] | near[pairs[:, 1]]
            fam = np.where(held & (fam >= FIBRE), GRIP_FIBRE, fam)
            fam = np.where(held & (fam == TIE), GRIP_TIE, fam).astype(np.uint8)
    # CSR with each directed bond's family code
    order = np.lexsort((pairs[:, 1], pairs[:, 0]))
    pairs, fam = pairs[order], fam[order]
    indptr, indices = csr_from_pairs(body.n, pairs)
    rows = np.concatenate([pairs[:, 0], pairs[:, 1]])
    cols = np.concatenate([pairs[:, 1], pairs[:, 0]])
    codes2 = np.concatenate([fam, fam])
    o = np.lexsort((cols, rows))
    bonds = Bonds(indptr, indices, codes2[o].astype(np.uint8))
    phi, err, overlap = _union_fraction(P, Q, d, box, gen, phi_samples)
    # free segments between consecutive junctions along each fibre
    pos = [[] for _ in range(P.shape[0])]
    L = np.linalg.norm(Q - P, axis=1)
    for i, j, s, t in zip(ci, cj, si, tj):
        pos[i].append(s * L[i])
        pos[j].append(t * L[j])
    segs = [np.diff(np.sort(p)) for p in pos if len(p) > 1]
    segs = np.concatenate(segs) if segs else np.zeros(0)
    by_fam = {name: int((np.minimum(fam, FIBRE) == k).sum()) for k, name in _FAMILY_NAMES.items()
              if (np.minimum(fam, FIBRE) == k).any()}
    info = MatInfo(arrangement=arrangement, seed=seed, box=tuple(float(b) for b in box), diameter=d,
                   spacing=lattice.spacing, n_fibres=int(P.shape[0]), n_points=int(body.n),
                   n_bonds=int(pairs.shape[0]), bonds_by_family=by_fam, phi_target=float(phi_target),
                   phi=phi, phi_fibres=float(lattice.area * L.sum() / np.prod(box)),
                   phi_error=err, phi_samples=int(phi_samples), overlap=overlap,
                   crossings_per_fibre=2.0 * ci.size / max(P.shape[0], 1),
                   mean_free_segment=float(segs.mean()) if segs.size else float("nan"),
                   directions=(Q - P) / L[:, None], lengths=L,
                   G_break_over_G0=lattice.G_break / lattice.fibre.G0, junction_tolerance=junction_tolerance)
    if not (math.isfinite(strength_scatter) and 0 <= strength_scatter < 0.5):
        raise ValueError(f"strength_scatter must be in [0, 0.5), got {strength_scatter!r}")
    return FibreMat(body=body, bonds=bonds,
                    material=lattice.families(junction_stiffness, junction_strength, strength_scatter),
                    lattice=lattice, info=info, fibre_of_point=fib)


def fibre_mat(size, fibre: FibreProperties, *, diameter: float, arrangement: str = "random2d",
              phi: float = 0.2, spacing: float | None = None, tie_stiffness: float = 0.1,
              spread_deg: float = 0.0, rng=None,
              junction_stiffness: float = 1.0, junction_strength: float = 1.0, junction_tolerance: float = 0.1,
              grip_width: float | None = None, unbreakable_grips: bool = True, cracks=(),
              strength_scatter: float = 0.002, phi_samples: int = 100_000, curve=None) -> FibreMat:
    """A mat of straight fibres, each the truss of :class:`FibreLattice`, joined where they cross.

    Parameters
    ----------
    size : (2W, 2L, t) [m]: x across, y the load direction, z the thickness
    fibre : FibreProperties (E_f, sigma_f, G0, density)
    diameter : fibre diameter d [m]
    arrangement : "random2d" (isotropic in-plane fibres lying in touching layers of spacing d, as
        electrospun mats are), "random3d" (the paper's rule: random points on opposite faces, the
        three face pairs in turn) or "aligned" (along y, on a grid when ``spread_deg`` = 0, else at
        random positions with a normal angular spread of ``spread_deg`` about y)
    phi : target solid volume fraction (default 0.2: electrospun mats are 70-90 % porous); fibres
        are added until the union of the fibres fills ``phi`` of the box (for "aligned" without
        spread: the grid with the nearest fibre count)
    spacing : station spacing h (the fibre horizon) [m]; default ``d / 2``
    rng : int seed or numpy Generator (required for the random arrangements)
    junction_stiffness, junction_strength : the junction family's c and s0 over the fibre's
        (1, 1: fused, the fibre's own material)
    junction_tolerance : fibres whose axes come within ``d (1 + tolerance)`` are joined
    grip_width : load strips "bottom" / "top" of this width at y = 0 and y = 2L (None: none)
    unbreakable_grips : bonds in and within one station of the grips never break
    cracks : pre-cracks (e.g. :func:`pdnet.scenes.centre_crack`): bonds they cut are not made
    strength_scatter : each section of a fibre (the bonds between two stations) breaks at
        ``s0 (1 + strength_scatter u)``, u one of 16 levels evenly spaced in [-1, 1], drawn per section
        from the seed: a fibre breaks at its weakest section, as real fibres do (a perfectly uniform
        PD bar reaches s0 in every section in the same step and shatters). Default 0.2 %.
    curve : the MD fibre's curve for the fibres' bond law (:class:`FibreLattice`); None: linear-brittle

    Returns
    -------
    FibreMat (``.info`` reports phi, fibres, junctions per fibre, mean free segment length)
    """
    box = np.asarray(size, dtype=float)
    if box.shape != (3,) or not np.all(np.isfinite(box) & (box > 0)):
        raise ValueError(f"size must be three positive lengths (2W, 2L, t) in m, got {size!r}")
    if arrangement not in ARRANGEMENTS:
        raise ValueError(f"arrangement must be one of {ARRANGEMENTS}, got {arrangement!r}")
    d = _positive("diameter", diameter)
    if d > box[2]:
        raise ValueError(f"diameter {d:.3g} m exceeds the mat thickness {box[2]:.3g} m")
    phi = _positive("phi", phi)
    if phi >= 0.9:
        raise ValueError(f"phi must be below 0.9 (a mat of straight fibres), got {phi}")
    if not (math.isfinite(junction_tolerance) and 0 <= junction_tolerance <= 1):
        raise ValueError(f"junction_tolerance must be in [0, 1], got {junction_tolerance!r}")
    lattice = FibreLattice(fibre, d, 0.5 * d if spacing is None else spacing, tie_stiffness, curve=curve)
    if isinstance(rng, np.random.Generator):
        gen, seed = rng, None
    elif isinstance(rng, (int, np.integer)) and not isinstance(rng, bool):
        gen, seed = np.random.default_rng(int(rng)), int(rng)
    elif rng is None and arrangement == "aligned" and spread_deg == 0:
        gen, seed = np.random.default_rng(0), None
    else:
        raise ValueError(f"rng must be an int seed or a numpy Generator (a mat is reproducible from its seed), "
                         f"got {rng!r}")
    spread = float(spread_deg)
    if not (math.isfinite(spread) and 0 <= spread <= 90):
        raise ValueError(f"spread_deg must be in [0, 90], got {spread_deg!r}")
    A = lattice.area
    if arrangement == "aligned" and spread == 0:
        P, Q = _aligned_grid(box, d, phi)
    else:
        stream = _fibre_stream(arrangement, box, d, gen, spread)
        P, Q, vol = [], [], 0.0
        # fibres are added until the union reaches phi; overlap is estimated as the fibres come in
        target = phi * float(np.prod(box))
        est_overlap = 0.0
        while True:
            while vol * (1.0 - est_overlap) < target:
                p, q = next(stream)
                P.append(p)
                Q.append(q)
                vol += A * float(np.linalg.norm(q - p))
            Pa, Qa = np.array(P), np.array(Q)
            phi_now, _, ov = _union_fraction(Pa, Qa, d, box, np.random.default_rng(12345), 20_000)
            if phi_now >= phi * 0.995 or len(P) > 1_000_000:
                break
            est_overlap = max(est_overlap, 1.0 - phi_now * float(np.prod(box)) / vol) + 0.002
        P, Q = Pa, Qa
    return _assemble(P, Q, lattice, box=box, arrangement=arrangement, seed=seed, phi_target=phi,
                     junction_tolerance=junction_tolerance, junction_stiffness=junction_stiffness,
                     junction_strength=junction_strength,
                     grips=None if grip_width is None else (1, _positive("grip_width", grip_width)),
                     unbreakable_grips=unbreakable_grips, cracks=list(cracks), gen=gen, phi_samples=phi_samples,
                     strength_scatter=float(strength_scatter))


def single_fibre(length: float, fibre: FibreProperties, *, diameter: float, spacing: float | None = None,
                 tie_stiffness: float = 0.1, grip_width: float | None = None,
                 unbreakable_grips: bool = False, strength_scatter: float = 0.002, rng=0,
                 weak_middle: bool = True, curve=None) -> FibreMat:
    """One free straight fibre along y (from y = 0 to ``length``), the truss of :class:`FibreLattice`.

    ``weak_middle``: the section at mid-length is the weakest (the lowest strength level, every
    other section drawn from the levels above it), so the fibre breaks there once, as a test fibre
    with a known weakest link; otherwise every section's level is drawn as in :func:`fibre_mat`.
    """
    L = _positive("length", length)
    d = _positive("diameter", diameter)
    lattice = FibreLattice(fibre, d, spacing, tie_stiffness, curve=curve)
    box = np.array([2 * d, L, 2 * d])
    P = np.array([[d, 0.0, d]])
    Q = np.array([[d, L, d]])
    return _assemble(P, Q, lattice, box=box, arrangement="single", seed=None, phi_target=1.0,
                     junction_tolerance=0.0, junction_stiffness=1.0, junction_strength=1.0,
                     grips=None if grip_width is None else (1, _positive("grip_width", grip_width)),
                     unbreakable_grips=unbreakable_grips, cracks=[], gen=np.random.default_rng(rng),
                     phi_samples=1000, strength_scatter=float(strength_scatter),
                     weak_section=max(1, int(round(L / lattice.spacing))) // 2 if weak_middle else None)
