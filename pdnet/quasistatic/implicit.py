"""Quasi-static fracture of a PD bond network, one event at a time (implicit, sequentially linear).

The body is a network of bonds, each a linear spring of stiffness ``k = c nu V_i V_j / r0`` [N/m]
along its reference direction ``e0`` (small displacements: the stretch of bond i-j is
``e0 . (u_j - u_i) / r0``), times the secant of its law's current tooth (:meth:`pdnet.law.BondLaw.
teeth`: 1 for an intact PMB bond, 0 once broken). The grips (two groups) are clamped and pulled
apart along ``axis``; every other point is free. Between two events the network is linear, so the
state at grip separation ``lam`` is ``lam`` times the state of a unit separation, and the
separation at which each bond reaches its limit is found exactly: the load is scaled to the next
critical bond (no load steps to choose, no bond overshoots its limit).

The event loop (displacement control, the sequentially linear analysis of Rots et al. 2008 with
the event-by-event breaking of lattice fracture codes):

1. solve the unit state with the current stiffness; each bond's critical separation is
   ``lam_b = limit_b / s_b`` (``s_b`` its stretch per unit separation);
2. if no bond is critical at the current separation, raise it to ``min lam_b`` (a point of the
   curve: the peak of this linear segment), and start an *avalanche*;
3. the bonds whose ``lam_b`` is within ``window`` (relative) of the smallest form one *event*: each
   moves to its next tooth (a brittle bond breaks); the network is solved again at the same
   separation; while some bond is over its limit there, the most critical ones break (the
   avalanche grows); when none is, the avalanche ends (a point of the curve after the load drop)
   and the loop goes back to 2.

Each stiffness change is a rank-one update ``K - dk g g^T`` of the free-free matrix. The matrix
is factorised once (SuperLU, COLAMD ordering) and the updates since the last factorisation are
applied by the Woodbury identity: one solve with the old factor per changed bond, a small dense
system, then a refactorisation after ``refactor_every`` changes. Floppy parts (a piece cut free
from both grips, a dangling end held by one bond, mechanisms of a truss) never make the solve
fail: every free degree of freedom carries a spring to ground of ``regularisation`` times the mean
diagonal stiffness (default 1e-12; what it changes is measured in
``docs/fracture.md``).

Energy, per event, all in J and exact for the linear segments: the work of the grips
``W = sum 1/2 (F_a + F_b)(lam_b - lam_a)``; the strain energy ``U = sum 1/2 k_b (s_b r0)^2``
over intact bonds; the energy the changed bonds held ``E_broken``; and the energy released by the
redistribution at fixed grips ``E_released = U_before - U_after - E_broken`` (>= 0: removing a
bond at fixed grips cannot raise the minimum of the potential energy). ``W = U + E_broken +
E_released`` holds to the accuracy of the solves (tested).
"""
from __future__ import annotations

import math
import time as _time
import warnings
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components
from scipy.sparse.linalg import splu
from threadpoolctl import threadpool_limits

try:                                    # LDL^T of a quasi-definite matrix (a binary wheel; SuperLU without it)
    import qdldl
except ImportError:                     # pragma: no cover - the wheel is a dependency
    qdldl = None

from ..errors import PDNetWarning
from ..material import Families, PMB

__all__ = ["BondNetwork", "FractureRun", "fracture"]


@dataclass
class BondNetwork:
    """The bonds of a body as undirected pairs (i < j), in SI, for matrix assembly.

    i, j : (P,) int64 point indices; r0 : (P,) [m]; e0 : (P, 3) unit reference directions;
    k : (P,) [N/m] the intact axial stiffness ``c nu V_i V_j / r0``; limit : (P, T) [-] the stretch at
    which each bond leaves each tooth (inf past its last tooth); secant : (P, T) [-] each tooth's
    secant (0 past the last: broken); tooth : (P,) int64 the current tooth; ``s00``, ``alpha``: the
    PMB's variable critical stretch (point clouds; alpha 0 for families); code : (P,) the bond's
    family code (0 for the PMB's single family).
    """

    i: np.ndarray
    j: np.ndarray
    r0: np.ndarray
    e0: np.ndarray
    k: np.ndarray
    limit: np.ndarray
    secant: np.ndarray
    tooth: np.ndarray
    code: np.ndarray
    s00: float = math.inf
    alpha: float = 0.0

    @property
    def n_pairs(self) -> int:
        return int(self.i.shape[0])

    def current_secant(self) -> np.ndarray:
        return self.secant[np.arange(self.n_pairs), self.tooth]

    def current_limit(self) -> np.ndarray:
        return self.limit[np.arange(self.n_pairs), self.tooth]

    @classmethod
    def from_body(cls, body, material, bonds=None, *, teeth_per_segment: int = 1, max_teeth: int | None = None,
                  volume_correction: bool | None = None) -> "BondNetwork":
        """The pairs of ``body``'s bonds (``bonds``: a :class:`pdnet.bonds.Bonds`, found from the
        PMB's horizon when None) with ``material`` (:class:`PMB` or :class:`Families`)."""
        x0 = np.asarray(body.positions, dtype=float)
        vol = np.asarray(body.volumes, dtype=float)
        if volume_correction is None:
            volume_correction = body.lattice_constant is not None
        half_lc = 0.5 * float(body.lattice_constant) if (volume_correction and body.lattice_constant) else 0.0
        if isinstance(material, Families):
            if bonds is None:
                raise ValueError("bonds: a body with bond families needs its bonds (e.g. mat.bonds)")
            ctab, _ = material.tables()
            laws = material.laws()
            plastic = sorted({f.name.split(" ")[0] for f in material.families
                              if getattr(f.law, "unloading", "damage") == "plastic"})
            if plastic:
                warnings.warn(f"fracture: the families {plastic} unload plastically; the sequentially linear "
                              "solver follows every law along its secant (the damage path), so a bond that "
                              "unloads here returns to the origin instead of keeping its permanent stretch",
                              PDNetWarning, stacklevel=3)
            horizon = None
            s00, alpha = math.inf, 0.0
        elif isinstance(material, PMB):
            if bonds is None:
                from ..bonds import find_bonds
                from ..units import KERNEL_UNITS as KU
                bonds = find_bonds(x0 / KU.length, material.horizon / KU.length, body)   # in kernel units
            ctab = [0.0, material.c]
            laws = [None, None]
            horizon = material.horizon
            s00, alpha = material.s00, material.alpha
        else:
            raise TypeError(f"material must be a pdnet.PMB or pdnet.Families, got {type(material).__name__}")
        rows = bonds.rows()
        cols = bonds.indices.astype(np.int64)
        keep = (rows < cols) & (bonds.code != 0)
        i, j, code = rows[keep], cols[keep], bonds.code[keep].astype(np.int64)
        d = x0[j] - x0[i]
        r0 = np.sqrt(np.einsum("ij,ij->i", d, d))
        if np.any(r0 <= 0.0):
            raise ValueError("bonds: two points of a bond coincide (zero reference length)")
        e0 = d / r0[:, None]
        if horizon is None:
            horizon = float(r0.max(initial=0.0))
        nu = np.ones_like(r0)
        if half_lc > 0.0:
            slope, offset = -1.0 / (2.0 * half_lc), 1.0 + (horizon - half_lc) / (2.0 * half_lc)
            near = np.abs(r0 - horizon) <= half_lc
            nu[near] = slope * r0[near] + offset
        c = np.asarray(ctab, dtype=float)[code]
        k = c * nu * vol[i] * vol[j] / r0
        # the teeth of each family's law (a PMB point cloud: one tooth; its limit is the variable s0)
        # a PMB point cloud: one tooth, broken at s00 (with alpha > 0 the solver's variable s0 decides
        # where this limit is finite)
        pmb_tooth = (np.array([s00]), np.array([1.0]))
        teeth = [None] + [law.teeth(teeth_per_segment, max_teeth) if law is not None else pmb_tooth
                          for law in laws[1:]]
        width = max(t[0].size for t in teeth[1:]) + 1
        lim_tab = np.full((len(teeth), width), math.inf)
        sec_tab = np.zeros((len(teeth), width))
        for row, t in enumerate(teeth[1:], start=1):
            lim_tab[row, :t[0].size] = t[0]
            sec_tab[row, :t[1].size] = t[1]
        return cls(i=i, j=j, r0=r0, e0=e0, k=k, limit=lim_tab[code], secant=sec_tab[code],
                   tooth=np.zeros(i.size, dtype=np.int64), code=code, s00=float(s00), alpha=float(alpha))


@dataclass
class FractureRun:
    """What :func:`fracture` returns (SI).

    The curve, one row per equilibrium state (two per avalanche: the segment's peak before it and
    the state after it): ``separation`` (n,) [m] the grips' separation increase, ``force`` (n,) [N]
    the mean of the two grips' reactions along the axis, ``strain`` (n,) separation / gauge,
    ``stress`` (n,) force / area [Pa]; ``changed`` (n,) bonds changed (broken or stepped down a
    tooth) so far, ``broken`` (n,) bonds broken so far; ``work``, ``strain_energy``, ``broken_energy``,
    ``released`` (n,) [J] cumulative (the energy balance of the module's docstring).
    Per avalanche (m,): ``avalanche_size`` bond changes, ``avalanche_separation`` [m].
    ``order`` (q,) the pair index of every bond change in order, ``order_event`` (q,) its event.
    ``network``: the :class:`BondNetwork` in its final state; ``gauge`` [m], ``area`` [m^2];
    ``wall_time`` [s]; ``factorisations``, ``solves``; ``stopped``: "failure", "max_strain",
    "max_events" or "no critical bond"; ``extra``: timings.
    """

    separation: np.ndarray
    force: np.ndarray
    strain: np.ndarray
    stress: np.ndarray
    changed: np.ndarray
    broken: np.ndarray
    work: np.ndarray
    strain_energy: np.ndarray
    broken_energy: np.ndarray
    released: np.ndarray
    avalanche_size: np.ndarray
    avalanche_separation: np.ndarray
    order: np.ndarray
    order_event: np.ndarray
    network: BondNetwork
    gauge: float
    area: float
    wall_time: float
    factorisations: int
    solves: int
    stopped: str
    extra: dict = field(default_factory=dict)

    @property
    def peak(self) -> tuple[float, float]:
        """(peak stress [Pa], strain at the peak [-])."""
        k = int(np.argmax(self.stress))
        return float(self.stress[k]), float(self.strain[k])

    @property
    def energy_error(self) -> float:
        """max |W - U - E_broken - E_released| / max W over the curve (the solves' accuracy)."""
        bal = self.work - self.strain_energy - self.broken_energy - self.released
        return float(np.abs(bal).max(initial=0.0) / max(float(np.abs(self.work).max(initial=0.0)), 1e-300))

    def broken_pairs(self) -> np.ndarray:
        """(r,) pair indices (into ``network``) of the broken bonds."""
        return np.flatnonzero(self.network.current_secant() == 0.0)


class _System:
    """K u = f on the free degrees of freedom with the prescribed grips, updated bond by bond.

    The factor of ``A`` (the free-free stiffness when last factorised, plus the spring to ground)
    solves every state: after changes ``dk_b`` of bonds b since then, ``K = A - G D G^T`` with
    ``G``'s columns the bonds' vectors on the free dofs and ``D = diag(dk)``, and the right-hand side
    ``f = f_A + G D w`` (``w_b`` the bond's vector on the prescribed dofs times their unit
    displacement). Woodbury: ``u = y + Z S^-1 G^T y`` with ``y = A^-1 f``, ``Z = A^-1 G`` (one solve
    per change) and ``S = D^-1 - G^T Z``.

    At each factorisation the pieces that the broken bonds cut from the load path are taken out of
    the system: a piece joined to one grip only moves with that grip (a rigid translation, no
    stretch), a piece joined to neither stays where it is (no load): both exactly, so only the
    load-bearing part is solved and its mechanisms alone lean on the spring to ground.
    """

    def __init__(self, net: BondNetwork, n_points: int, grip_lo: np.ndarray, grip_hi: np.ndarray, axis: int,
                 regularisation: float, refactor_every: int, clamped: bool = True, factor: str = "auto"):
        self.net = net
        self.factor = factor
        self.clamped = bool(clamped)
        self.n = n_points
        self.ndof = 3 * n_points
        self.lo, self.hi, self.axis = grip_lo, grip_hi, axis
        self.reg = float(regularisation)
        # refactor_every None: refactorise when the low-rank terms have cost as many floating-point
        # operations as a factorisation (the balance of the two, counted, not timed: the choice, and so
        # every result to the last bit, is the same on a busy and on a quiet machine; at most as many
        # changes as WOODBURY_BYTES of A^-1 G hold)
        self.refactor_every = refactor_every
        self.capacity = int(refactor_every) if refactor_every is not None else \
            int(min(1024, max(16, WOODBURY_BYTES / (8.0 * 3 * n_points))))
        # each pair's 6 dofs and its vector g = (-e0 on i, +e0 on j)
        self.dofs = np.concatenate([3 * net.i[:, None] + np.arange(3), 3 * net.j[:, None] + np.arange(3)], axis=1)
        self.g = np.concatenate([-net.e0, net.e0], axis=1)
        P = net.n_pairs
        # the unit stretch of every pair: s = B u
        self.B = sp.csr_matrix(((self.g / net.r0[:, None]).ravel(), self.dofs.ravel(), np.arange(0, 6 * P + 1, 6)),
                               shape=(P, self.ndof))
        self.sec = net.current_secant().copy()
        self.lim = net.current_limit().copy()
        self.factorisations = 0
        self.solves = 0
        self.factor_time = 0.0
        self.solve_time = 0.0
        self.factorise()

    def set_teeth(self, pairs):
        """Refresh the current secant and limit of ``pairs`` after their teeth changed."""
        rows = np.arange(self.net.n_pairs)[pairs]
        self.sec[pairs] = self.net.secant[rows, self.net.tooth[pairs]]
        self.lim[pairs] = self.net.limit[rows, self.net.tooth[pairs]]

    def _partition(self, live):
        """(prescribed (ndof,) bool, unit displacement (ndof,)) for the pieces of the live network."""
        n, net = self.n, self.net
        adj = sp.coo_matrix((np.ones(live.size), (net.i[live], net.j[live])), shape=(n, n))
        _, label = connected_components(adj, directed=False)
        nl = label.max() + 1
        has_lo = np.zeros(nl, dtype=bool)
        has_lo[label[self.lo]] = True
        has_hi = np.zeros(nl, dtype=bool)
        has_hi[label[self.hi]] = True
        on_lo, on_hi = np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
        on_lo[self.lo] = True
        on_hi[self.hi] = True
        loaded = has_lo[label] & has_hi[label]
        fixed_pt = on_lo | on_hi | ~loaded
        shift = np.where(on_lo | (has_lo[label] & ~loaded), -0.5, np.where(on_hi | (has_hi[label] & ~loaded), 0.5, 0.0))
        prescribed = np.repeat(fixed_pt, 3)
        if not self.clamped:
            # grips that hold the load direction only: the grips' points slide freely across it
            grip = (on_lo | on_hi) & loaded
            for a in range(3):
                if a != self.axis:
                    prescribed[3 * np.flatnonzero(grip) + a] = False
        u_p = np.zeros(self.ndof)
        u_p[self.axis::3] = shift
        return prescribed, u_p

    def factorise(self):
        t0 = _time.perf_counter()
        kb = self.net.k * self.sec
        live = np.flatnonzero(kb > 0.0)
        self.prescribed, self.u_p = self._partition(live)
        self.free = np.flatnonzero(~self.prescribed)
        self.dof_map = np.full(self.ndof, -1, dtype=np.int64)
        self.dof_map[self.free] = np.arange(self.free.size)
        g, dofs = self.g[live], self.dofs[live]
        vals = (kb[live, None, None] * g[:, :, None] * g[:, None, :]).ravel()
        r = np.repeat(dofs, 6, axis=1).ravel()
        c = np.tile(dofs, (1, 6)).ravel()
        Kfull = sp.coo_matrix((vals, (r, c)), shape=(self.ndof, self.ndof)).tocsr()
        # a dof no bond acts along (the out-of-plane dof of a single layer of points) carries no
        # stiffness and no load: it stays at rest, exactly
        idle = Kfull.diagonal() == 0.0
        if np.any(idle & ~self.prescribed):
            self.prescribed = self.prescribed | idle
            self.free = np.flatnonzero(~self.prescribed)
            self.dof_map = np.full(self.ndof, -1, dtype=np.int64)
            self.dof_map[self.free] = np.arange(self.free.size)
        Kf = Kfull[self.free]
        Kff = Kf[:, self.free]
        Kfp = Kf[:, np.flatnonzero(self.prescribed)]
        if not hasattr(self, "ground"):      # fixed at the intact network's mean diagonal for the whole run
            diag = Kff.diagonal()
            self.ground = self.reg * (float(diag[diag > 0].mean()) if np.any(diag > 0) else 1.0)
        nf = self.free.size
        if nf:
            A = (Kff + sp.identity(nf, format="csr") * self.ground).tocsc()
            self.lu = _Factor(A, self.factor)
            self.f_A = -(Kfp @ self.u_p[self.prescribed])
            self.y_A = self.lu.solve(self.f_A)
            self.solves += 1
        else:
            self.lu, self.f_A, self.y_A = None, np.zeros(0), np.zeros(0)
        self.factor_cost = self.lu.cost if self.lu is not None else 0.0
        self.overhead = 0.0             # operations of the Woodbury terms since: refactor when it passes the factor's
        m = self.capacity
        self.m = 0
        self.pos = np.zeros((m, 6), dtype=np.int64)     # the changed pairs' free dofs (nf: none)
        self.val = np.zeros((m, 6))
        self.dk = np.zeros(m)
        self.w = np.zeros(m)
        self.Zt = np.zeros((m, nf + 1))                 # A^-1 G, one row per change; a zero column at nf
        self.GtZ = np.zeros((m, m))
        self.factorisations += 1
        self.factor_time += _time.perf_counter() - t0

    def change(self, pairs: np.ndarray, dk: np.ndarray):
        """Lower the stiffness of ``pairs`` by ``dk`` [N/m] (after :meth:`set_teeth`)."""
        t0 = _time.perf_counter()
        keep = dk != 0.0
        pairs, dk = pairs[keep], dk[keep]
        if pairs.size == 0:
            return
        full = self.m + pairs.size > self.capacity
        costly = self.refactor_every is None and self.overhead > self.factor_cost
        if full or costly or self.lu is None:
            self.factorise()            # the teeth are already updated: the new factor has them
            return
        nf = self.free.size
        q = pairs.size
        dofs = self.dofs[pairs]
        fm = self.dof_map[dofs]
        on = fm >= 0
        gv = self.g[pairs]
        a, b = self.m, self.m + q
        self.pos[a:b] = np.where(on, fm, nf)
        self.val[a:b] = np.where(on, gv, 0.0)
        self.w[a:b] = np.sum(np.where(on, 0.0, gv * self.u_p[dofs]), axis=1)
        self.dk[a:b] = dk
        G = np.zeros((nf, q))
        rows = np.repeat(np.arange(q), 6)
        np.add.at(G, (self.pos[a:b].ravel()[on.ravel()], rows[on.ravel()]), self.val[a:b].ravel()[on.ravel()])
        Znew = self.lu.solve(G)
        self.solves += 1
        self.Zt[a:b, :nf] = Znew.T
        self.m = b
        # G^T Z of the grown set (symmetric): the new rows against every change so far
        block = self._gt(self.Zt[a:b].T)                 # (b, q): G_all^T Z_new
        self.GtZ[:b, a:b] = block
        self.GtZ[a:b, :b] = block.T
        self.overhead += 12.0 * b * q                    # 6 entries of g per change, a multiply and an add
        self.solve_time += _time.perf_counter() - t0

    def _gt(self, V):
        """G^T V for the changes so far (V: (nf + 1, q), its last row zero)."""
        m = self.m
        return np.einsum("mk,mkq->mq", self.val[:m], V[self.pos[:m]])

    def solve(self, b: np.ndarray) -> np.ndarray:
        """``K^-1 b`` on the free dofs with the current stiffness (b: (nf,))."""
        t0 = _time.perf_counter()
        y = np.concatenate([self.lu.solve(b), [0.0]])
        self.solves += 1
        m = self.m
        if m:
            S = np.diag(1.0 / self.dk[:m]) - self.GtZ[:m, :m]
            y += np.linalg.solve(S, self._gt(y[:, None])[:, 0]) @ self.Zt[:m]
        self.solve_time += _time.perf_counter() - t0
        return y[:-1]

    def unit_state(self) -> np.ndarray:
        """(ndof,) the displacement of a unit grip separation with the current stiffness."""
        t0 = _time.perf_counter()
        u = self.u_p.copy()
        if self.lu is not None:
            m = self.m
            y = np.concatenate([self.y_A, [0.0]])
            if m:
                Zt = self.Zt[:m]
                y += (self.dk[:m] * self.w[:m]) @ Zt
                S = np.diag(1.0 / self.dk[:m]) - self.GtZ[:m, :m]
                y += np.linalg.solve(S, self._gt(y[:, None])[:, 0]) @ Zt
            u[self.free] = y[:-1]
            # two products with Zt (m x nf), the m x m system, G^T y
            self.overhead += 4.0 * m * self.free.size + m**3 / 3.0 + 12.0 * m
        self.solve_time += _time.perf_counter() - t0
        return u


#: the memory of the low-rank terms' A^-1 G (bytes): it bounds the changes between factorisations.
#: On the paper-size mat (273 000 points) a factorisation takes about 19 s, and 128 MB held 19
#: changes: refactorised that often, its first 60 events took 1.45 s each (docs/fracture.md, "Speed")
WOODBURY_BYTES = 512e6

#: the factorisations of the free stiffness: "auto" is QDLDL where installed, else SuperLU
FACTORS = ("auto", "qdldl", "superlu")


class _Factor:
    """A factorisation of the free stiffness ``A`` (CSC, symmetric positive definite: every free dof
    rests on the ground springs): ``solve(b)`` for one right-hand side (n,) or several (n, q), and
    ``cost``, the factorisation's cost in operations of the dense Woodbury terms (when to factorise
    again, :meth:`_System.change`).

    * ``qdldl``: L D L^T by QDLDL with its approximate-minimum-degree ordering. On the stiffness of
      the random mats (docs/fracture.md, "Speed") it factorises 2.8x (200 um) to 40x (400 um) faster
      than SuperLU and its solves take 0.34x and 0.17x the time: one triangular factor of half the
      entries, against L and U of SuperLU's symmetric mode.
    * ``superlu``: SciPy's SuperLU in its symmetric mode (a minimum-degree ordering of A + A^T,
      pivots on the diagonal)."""

    def __init__(self, A, kind: str):
        if kind == "auto":
            kind = "qdldl" if qdldl is not None else "superlu"
        self.kind = kind            # (fracture refused "qdldl" without the package before building anything)
        if kind == "qdldl":
            self._f = qdldl.Solver(A)
            col = np.diff(self._f.factors()[0].indptr).astype(np.float64)
            self.cost = FACTOR_WEIGHT_LDL * float(col @ col)
        else:
            self._f = splu(A, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True})
            self.cost = _factor_cost(self._f)

    def solve(self, b: np.ndarray) -> np.ndarray:
        if self.kind == "superlu" or b.ndim == 1:
            return self._f.solve(np.ascontiguousarray(b))
        return np.column_stack([self._f.solve(np.ascontiguousarray(b[:, k])) for k in range(b.shape[1])])


#: what one operation of the sparse factorisation (with the assembly and the partition that come with
#: it) costs in operations of the dense Woodbury terms: measured 11-16 on the notched random mats of
#: 100-300 um (3.6-7.0 ns against 0.32-0.55 ns per operation, one thread, AVX2); it sets only when the
#: matrix is factorised again (the speed), never a result's accuracy
FACTOR_WEIGHT = 12.0


def _factor_cost(lu) -> float:
    """The cost of a sparse LU factorisation with the factors ``lu.L``, ``lu.U``, in operations of
    the dense terms: :data:`FACTOR_WEIGHT` times ``2 sum_j |L[:, j]| |U[j, :]|`` (each pivot's column
    of L against its row of U, the usual count of the elimination's multiply-adds)."""
    L, U = lu.L, lu.U
    col_l = np.diff(L.indptr).astype(np.float64)                 # CSC: the entries of each column of L
    row_u = np.bincount(U.indices, minlength=U.shape[0]).astype(np.float64)
    return FACTOR_WEIGHT * 2.0 * float(col_l @ row_u)


#: the same for QDLDL's L D L^T, whose cost is counted as ``sum_j |L[:, j]|^2``: measured on the
#: random mats of 200 and 400 um (factorisation time over that count, against 0.45 ns per dense
#: operation, one thread, AVX2)
FACTOR_WEIGHT_LDL = 12.0


def fracture(body, material=None, bonds=None, *, grips=("bottom", "top"), axis: int = 1, area: float | None = None,
             max_strain: float = math.inf, stop_fraction: float = 0.01, window: float = 1e-6,
             max_events: int = 1_000_000, refactor_every: int | None = None, regularisation: float = 1e-12,
             teeth_per_segment: int = 1, max_teeth: int | None = None, volume_correction: bool | None = None,
             grip: str = "clamped", protect: float = 0.0, factor: str = "auto", progress=None) -> FractureRun:
    """Pull ``body`` apart between its clamped ``grips`` and follow its fracture event by event.

    Parameters
    ----------
    body, material, bonds : the body (points, volumes, groups), a :class:`pdnet.PMB` or
        :class:`pdnet.Families`, and its bonds (required with families); or a fibre mat
        (:func:`pdnet.scenes.fibre_mat`) whole, which carries the three
    grips : the two groups (first pulled towards -axis, second towards +axis)
    grip : "clamped" (all three components of the grips' points held, as a tensile machine's
        wedge grips) or "sliding" (the load direction only: the grips' points slide freely across
        it, so the specimen contracts laterally without the clamp's corner stresses)
    axis : the load direction (0, 1, 2)
    area : the cross-section for the nominal stress [m^2] (default: a mat's box across the axis,
        else the points' bounding box across it)
    protect : [m] bonds with an end within this distance of a grip's edge never break (the end tabs
        of a composite specimen: the failure is made to start in the gauge, not at the clamps)
    max_strain : stop when the grips' separation over the gauge passes it
    stop_fraction : stop at complete failure: bonds broken and the force after an avalanche below
        this fraction of the peak
    window : bonds whose critical separation is within this relative window of the smallest break
        together (one event): bonds that equilibrium cannot tell apart
    refactor_every : bond changes applied by low-rank updates before the matrix is factorised again
        (None, the default: whenever the updates have cost as much time as one factorisation)
    regularisation : the spring to ground of every free dof, relative to the mean diagonal stiffness
    teeth_per_segment : the saw-tooth resolution of tabulated laws (:meth:`pdnet.law.BondLaw.teeth`)
    max_teeth : at most that many teeth per tabulated law (None: a tooth per kink; a law from an MD
        curve has hundreds, each a bond change for the solver: :meth:`pdnet.law.BondLaw.teeth`)
    factor : the factorisation of the stiffness: "qdldl" (L D L^T, the qdldl package), "superlu"
        (SciPy's), "auto" (qdldl where installed); the results agree to round-off (docs/fracture.md)
    progress : called as ``progress(state_index, strain, stress)`` after each avalanche

    Returns
    -------
    FractureRun
    """
    if grip not in ("clamped", "sliding"):
        raise ValueError(f"grip must be 'clamped' or 'sliding', got {grip!r}")
    if factor not in FACTORS:
        raise ValueError(f"factor must be one of {', '.join(FACTORS)}, got {factor!r}")
    if factor == "qdldl" and qdldl is None:
        raise ValueError("factor='qdldl': the qdldl package is not installed (pip install qdldl)")
    if not (math.isfinite(protect) and protect >= 0.0):
        raise ValueError(f"protect must be a length >= 0 [m], got {protect!r}")
    if axis not in (0, 1, 2):
        raise ValueError(f"axis must be 0, 1 or 2, got {axis!r}")
    for name, v, lo in (("window", window, 0.0), ("regularisation", regularisation, 0.0),
                        ("stop_fraction", stop_fraction, 0.0)):
        if not (math.isfinite(v) and v >= lo):
            raise ValueError(f"{name} must be a finite number >= {lo}, got {v!r}")
    if refactor_every is not None and (int(refactor_every) != refactor_every or refactor_every < 1):
        raise ValueError(f"refactor_every must be a positive integer or None, got {refactor_every!r}")
    if not (max_strain > 0):
        raise ValueError(f"max_strain must be > 0, got {max_strain!r}")
    t_start = _time.perf_counter()
    if hasattr(body, "body") and hasattr(body, "bonds") and hasattr(body, "material"):     # a fibre mat
        mat = body
        body, material = mat.body, material if material is not None else mat.material
        bonds = bonds if bonds is not None else mat.bonds
        if area is None and getattr(mat, "info", None) is not None:
            box = mat.info.box
            area = float(np.prod([box[a] for a in range(3) if a != axis]))
    if material is None:
        raise ValueError("material: give a pdnet.PMB or pdnet.Families (or a fibre mat, which carries its own)")
    for g in grips:
        if g not in body.groups:
            raise ValueError(f"grips: the body has no group {g!r} (groups: {sorted(body.groups)})")
    lo_pts, hi_pts = body.group(grips[0]), body.group(grips[1])
    x0 = np.asarray(body.positions, dtype=float)
    gauge = float(x0[hi_pts, axis].min() - x0[lo_pts, axis].max())
    if not gauge > 0:
        raise ValueError(f"grips: {grips[1]!r} must lie beyond {grips[0]!r} along axis {axis}")
    if area is None:
        ext = x0.max(axis=0) - x0.min(axis=0)
        area = float(np.prod([ext[a] for a in range(3) if a != axis]))
    net = BondNetwork.from_body(body, material, bonds, teeth_per_segment=teeth_per_segment, max_teeth=max_teeth,
                                volume_correction=volume_correction)
    if protect > 0.0:
        # the tabs: bonds with an end within ``protect`` of a grip never break
        ya = x0[:, axis]
        lo_edge, hi_edge = x0[lo_pts, axis].max(), x0[hi_pts, axis].min()
        tab = (ya <= lo_edge + protect) | (ya >= hi_edge - protect)
        held = tab[net.i] | tab[net.j]
        net.limit[held] = np.inf
    # one BLAS thread: the dense terms are small, and a threaded BLAS on a machine whose cores are
    # busy waits for them at every product (measured: docs/fracture.md, "Speed")
    with threadpool_limits(limits=1, user_api="blas"):
        system = _System(net, body.n, lo_pts, hi_pts, axis, regularisation, refactor_every, clamped=grip == "clamped",
                         factor=factor)
        run = _Events(system, net, body, lo_pts, hi_pts, axis, gauge, area, window, stop_fraction, progress)
        stopped = run.linear(max_strain * gauge, max_events)
    if run.ground_share > 1e-3:
        warnings.warn(f"fracture: the springs to ground held {100 * run.ground_share:.2g} % of the stored energy "
                      f"(regularisation {regularisation:g}): the curve leans on them; give a smaller regularisation",
                      PDNetWarning, stacklevel=2)
    c = run.curve
    sep_a = np.asarray(c["separation"])
    force_a = np.asarray(c["force"])
    return FractureRun(separation=sep_a, force=force_a, strain=sep_a / gauge, stress=force_a / area,
                       changed=np.asarray(c["changed"]), broken=np.asarray(c["broken"]), work=np.asarray(c["work"]),
                       strain_energy=np.asarray(c["strain_energy"]), broken_energy=np.asarray(c["broken_energy"]),
                       released=np.asarray(c["released"]),
                       avalanche_size=np.asarray(run.aval_size, dtype=np.int64),
                       avalanche_separation=np.asarray(run.aval_sep),
                       order=np.asarray(run.order, dtype=np.int64), order_event=np.asarray(run.order_event, dtype=np.int64),
                       network=net, gauge=gauge, area=area, wall_time=_time.perf_counter() - t_start,
                       factorisations=system.factorisations, solves=system.solves, stopped=stopped,
                       extra={"factor": system.lu.kind if system.lu is not None else factor,
                              "factor_time": system.factor_time, "solve_time": system.solve_time,
                              "events": run.event, "ground_stiffness": system.ground,
                              "ground_energy_share": run.ground_share})


class _Events:
    """The event loop of :func:`fracture`: the curve, the avalanches and the energy balance."""

    KEYS = ("separation", "force", "changed", "broken", "work", "strain_energy", "broken_energy", "released")

    def __init__(self, system, net, body, lo_pts, hi_pts, axis, gauge, area, window, stop_fraction, progress):
        self.system, self.net, self.n, self.axis = system, net, body.n, axis
        self.gauge, self.area, self.window, self.stop_fraction = gauge, area, window, stop_fraction
        self.progress = progress
        self.on_hi = np.zeros(self.n, dtype=bool)
        self.on_hi[hi_pts] = True
        self.on_lo = np.zeros(self.n, dtype=bool)
        self.on_lo[lo_pts] = True
        # the grips' reactions along the axis per unit bond tension (small displacements): the grip
        # holds its points against the bonds' pull, -sum of their force on the high grip, +sum on the low
        ea = net.e0[:, axis]
        self.react = 0.5 * (-ea * (self.on_hi[net.i].astype(float) - self.on_hi[net.j])
                            + ea * (self.on_lo[net.i].astype(float) - self.on_lo[net.j]))
        self.kr = net.k * net.r0 ** 2              # 1/2 kr sec s^2: a bond's energy at stretch s
        self.curve = {k: [] for k in self.KEYS}
        self.aval_size, self.aval_sep, self.order, self.order_event = [], [], [], []
        self.W = self.Eb = self.Er = 0.0
        self.n_changed = self.n_broken = 0
        self.peak = 0.0
        self.event = 0
        self.last_ground = 0.0          # the springs to ground's energy per unit separation^2 of the last state
        self.max_ground = self.max_U = 0.0

    @property
    def ground_share(self) -> float:
        """The springs to ground's largest energy over the largest stored energy of the run."""
        return self.max_ground / self.max_U if self.max_U > 0.0 else 0.0

    def record(self, lam, f, U):
        self.max_ground = max(self.max_ground, self.last_ground * lam * lam)
        self.max_U = max(self.max_U, U)
        for k, v in zip(self.KEYS, (lam, f, self.n_changed, self.n_broken, self.W, U, self.Eb, self.Er)):
            self.curve[k].append(v)

    def limits(self, s):
        """(P,) each live bond's current limit at stretches ``s`` (inf for broken bonds): its tooth's,
        and for a PMB point cloud with alpha > 0 ``min(s0_i, s0_j)``, ``s0 = s00 - alpha min_j s``."""
        system, net = self.system, self.net
        live = system.sec > 0.0
        lim = np.where(live, system.lim, np.inf)
        if net.alpha > 0.0:
            m = np.full(self.n, np.inf)
            np.minimum.at(m, net.i[live], s[live])
            np.minimum.at(m, net.j[live], s[live])
            m = np.where(np.isfinite(m), m, 0.0)
            lim = np.where(live & np.isfinite(system.lim), net.s00 - net.alpha * np.maximum(m[net.i], m[net.j]),
                           np.inf)
        return lim

    def change(self, hit, s_hit):
        """Move bonds ``hit`` (at stretches ``s_hit``) to their next tooth; returns the energy they give up [J]."""
        system, net = self.system, self.net
        kb_old = net.k[hit] * system.sec[hit]
        net.tooth[hit] += 1
        system.set_teeth(hit)
        dk = kb_old - net.k[hit] * system.sec[hit]
        e_bonds = float(np.sum(0.5 * dk * (s_hit * net.r0[hit]) ** 2))
        system.change(hit, dk)
        self.Eb += e_bonds
        self.n_changed += hit.size
        self.n_broken += int(np.count_nonzero(system.sec[hit] == 0.0))
        self.order.extend(hit.tolist())
        self.order_event.extend([self.event] * hit.size)
        self.aval_size[-1] += hit.size
        self.event += 1
        return e_bonds

    def end_of_avalanche(self, lam, f, U) -> bool:
        """Record the state after an avalanche; True at complete failure."""
        self.record(lam, f, U)
        if self.progress is not None:
            self.progress(len(self.curve["force"]) - 1, lam / self.gauge, f / self.area)
        return self.n_broken > 0 and f < self.stop_fraction * self.peak

    def start_avalanche(self, lam, f):
        """A new avalanche at separation ``lam`` with the grip force ``f`` before it."""
        self.peak = max(self.peak, f)
        self.aval_sep.append(lam)
        self.aval_size.append(0)

    def linear(self, lam_max, max_events) -> str:
        """Small displacements: between two events every state is lam times the unit state."""
        system, net = self.system, self.net

        def state(u):
            """(unit stretches, force per unit separation [N/m], stored energy per unit separation^2)."""
            s = system.B @ u
            f = float(self.react @ (net.k * system.sec * s * net.r0))
            uf = u[system.free]
            e_bonds = 0.5 * float(np.sum(self.kr * system.sec * s * s))
            self.last_ground = 0.5 * system.ground * float(uf @ uf)
            return s, f, e_bonds + self.last_ground

        def critical(s):
            """(P,) the separation at which each bond reaches its limit (inf: never)."""
            with np.errstate(divide="ignore", invalid="ignore"):
                lam_b = np.where(s > 0.0, system.lim / s, np.inf)
                if net.alpha > 0.0:
                    # the variable limit scales with the state too: s lam = s00 - alpha lam m
                    lim = self.limits(s)
                    denom = s + (net.s00 - lim)
                    lam_b = np.where(denom > 0.0, net.s00 / denom, np.inf)
            return np.where(system.sec > 0.0, lam_b, np.inf)

        lam = 0.0
        s, f1, e1 = state(system.unit_state())
        lam_b = critical(s)
        self.record(0.0, 0.0, 0.0)
        while self.event < max_events:
            lam_min = float(lam_b.min(initial=np.inf))
            if lam_min > lam:
                if self.event and self.end_of_avalanche(lam, f1 * lam, e1 * lam * lam):
                    return "failure"
                if not math.isfinite(lam_min):
                    return "no critical bond"
                # raise the load to the next critical bond: a linear segment of the curve
                lam_to = min(lam_min, lam_max)
                self.W += 0.5 * f1 * (lam_to * lam_to - lam * lam)
                lam = lam_to
                self.record(lam, f1 * lam, e1 * lam * lam)
                if lam_to < lam_min:
                    return "max_strain"
                self.start_avalanche(lam, f1 * lam)
            # one event: the bonds within the window of the most critical
            hit = np.flatnonzero(lam_b <= lam_min * (1.0 + self.window))
            U_before = e1 * lam * lam
            e_bonds = self.change(hit, s[hit] * lam)
            s, f1, e1 = state(system.unit_state())
            lam_b = critical(s)
            self.Er += U_before - e1 * lam * lam - e_bonds
        self.record(lam, f1 * lam, e1 * lam * lam)
        return "max_events"
