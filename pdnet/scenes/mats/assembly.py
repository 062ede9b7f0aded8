"""Assembly: the points and bonds of every fibre's truss, the junctions, pre-cracks and grips, in
one :class:`FibreMat`; :func:`fibre_mat` (a mat of an arrangement) and :func:`single_fibre`."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...body import Body
from ...bonds import Bonds, csr_from_pairs
from ...material import Families
from ..networks import _positive
from .fibre import _ANGLES, _STRANDS, FIBRE, GRIP_FIBRE, GRIP_TIE, JUNCTION, STRENGTH_LEVELS, TIE, _FAMILY_NAMES
from .fibre import FibreLattice, FibreProperties, _station_bonds
from .geometry import ARRANGEMENTS, _aligned_grid, _fibre_stream, _frame, _union_fraction
from .info import MatInfo, affine_modulus
from .junctions import _crossings, _junction_pairs

__all__ = ["FibreMat", "fibre_mat", "single_fibre"]


@dataclass
class FibreMat:
    """A fibre-resolved mat: its body, bond families and bonds. ``Simulation(mat, boundary, ...)`` takes
    it whole; :func:`pdnet.protocols.pull_mat` pulls it to failure between its grips."""

    body: Body
    bonds: Bonds
    material: Families
    lattice: FibreLattice
    info: MatInfo
    fibre_of_point: np.ndarray

    def affine_modulus(self, axis: int = 1, *, lateral: str = "clamped", plane_stress: bool = True) -> float:
        """E along ``axis`` of the affine (Cox) network of these fibres [Pa] (see :func:`affine_modulus`).

        ``lateral="clamped"`` (the default): uniaxial strain, ``phi_fibres E_f <n_axis^4>``, the
        reference of :func:`pdnet.protocols.pull_mat`, whose grips hold x and z;
        ``lateral="free"``: uniaxial stress (the mat free to contract across the load).

        ``phi_fibres`` is the fibres' own volume fraction ``A sum(l) / V``: where two fibres of one
        layer cross, both keep their whole section through the crossing, so the shared volume,
        counted once in ``phi``, carries load twice.
        """
        return affine_modulus(self.info.directions, self.info.lengths, self.info.phi_fibres * self.lattice.fibre.E,
                              axis, lateral=lateral, plane_stress=plane_stress)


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
