"""The integrators of a simulation: how its steps are taken, over which bond list, with which buffers.

:class:`pdnet.Simulation` holds the body, its state and the observables; its integrator holds the
force path chosen at set-up (:mod:`pdnet.kernels.paths`: float64 or float32, variable or constant
s0, a tabulated law), the rows the force loop runs over (all bonds, or the intact ones only with
``compact=True``), the float32 mirrors and the step loop's work buffers, and takes the steps:

* :class:`FusedLoop` (``bond_list="full"``, the default): the fused step loop
  (:data:`pdnet.kernels.ADVANCE`), two parallel passes per step;
* :class:`HalfList` (``bond_list="half"``): each bond evaluated once (:mod:`pdnet.halfbonds`), one
  kernel after the other, the codes written back to the simulation's bonds when it returns.

Each computes the set-up force with its own bond list's force pass (:meth:`FusedLoop.forces`).
"""
from __future__ import annotations

import numpy as np

from . import kernels as K
from .kernels import step as S
from .bonds import Bonds
from .halfbonds import half_bond_forces, half_bonds, new_accumulator

__all__ = ["FusedLoop", "HalfList", "integrator", "choose_bond_list", "HALF_MIN_BONDS_PER_POINT", "HALF_MIN_BONDS"]

# bond_list="auto" takes the half list from these many directed bonds per point and in all (the step
# loop's time, full over half, benchmarks/default_path.py on an AVX2 CPU, docs/engine.md: 2.20 at 389
# bonds per point, 1.94 at 78, 1.47 at 28 on 40 000 points; 1.20 on 1 thread and 0.93 on 2 at 26 on
# 2 025 points; 0.96 on a fibre mat of 8.4; on AVX-512 the half list was 1.08-1.12x at 389)
HALF_MIN_BONDS_PER_POINT = 20
HALF_MIN_BONDS = 100_000


def choose_bond_list(setup, n_points: int, n_directed: int) -> tuple[str, str]:
    """(bond list, why) of a simulation: ``setup.bond_list`` where it is "full" or "half"; for "auto"
    the half list (each bond once) where it runs the simulation (float64, no compaction, no
    tabulated law; natively or in the LAMMPS mode, with or without contact) and its rows are long
    enough to gain, else the full list."""
    if setup.bond_list != "auto":
        return setup.bond_list, "given"
    from .setup import has_tabulated_law
    why = []
    if setup.precision != "float64":
        why.append(setup.precision)
    if setup.compact:
        why.append("compaction")
    if has_tabulated_law(setup.material):
        why.append("a tabulated bond law")
    if why:
        return "full", "auto: the half list does not run " + ", ".join(why)
    per_point = n_directed / max(n_points, 1)
    if per_point < HALF_MIN_BONDS_PER_POINT or n_directed < HALF_MIN_BONDS:
        return "full", (f"auto: {per_point:.0f} bonds per point, {n_directed} in all (the half list from "
                        f"{HALF_MIN_BONDS_PER_POINT} and {HALF_MIN_BONDS})")
    return "half", f"auto: {per_point:.0f} bonds per point, {n_directed} in all"


class FusedLoop:
    """The fused step loop over the full bond list, and the set-up force (module docstring)."""
    name = "fused"

    def __init__(self, sim, fast_alpha0: bool = False):
        self.sim = sim
        n = sim.body.n
        self.cand = np.zeros(n, dtype=np.int32)
        # the general loop (variable s0, every row) or the optimised one: compacted rows, float32,
        # or the constant-s0 loop (alpha = 0, bond families)
        self.opt = sim.precision == "float32" or sim.compact or (fast_alpha0 and sim.alpha == 0.0) \
            or sim.setup.families
        self.track_min = not self.opt or sim.alpha != 0.0
        self.slot = np.zeros(0, dtype=np.int64)
        self.rows = sim.bonds                   # the rows the force loop runs over
        self.dead_in_rows = 0
        self.alive_total = 0
        if sim.compact:
            self.recompact()
        f32 = sim.precision == "float32"
        m = n if f32 else 0
        self.x032 = sim.x0.astype(np.float32) if f32 else np.zeros((0, 3), dtype=np.float32)
        self.u32 = np.zeros((m, 3), dtype=np.float32)
        self.vol32 = sim.vol.astype(np.float32) if f32 else np.zeros(0, dtype=np.float32)
        self.ctab32 = sim.ctab.astype(np.float32)
        self.stab32 = sim.stab.astype(np.float32)
        self.s032 = np.empty(m, dtype=np.float32)
        # work buffers of the step loop (no step allocates)
        self.rowbuf = np.empty(n)
        self.pbuf = np.zeros(3 * n)
        self.gbuf = np.zeros(3 * len(sim.driven))
        self.frames = np.zeros((64, 3), dtype=np.int64)
        self.vals = np.zeros(64)

    def restored(self):
        """The simulation's state was replaced (a checkpoint): the rows are compacted again at the
        next advance, where compaction is on (it counts the intact bonds)."""

    def recompact(self):
        """Rebuild the force loop's rows from the bonds intact now (compact=True)."""
        sim = self.sim
        ptr, idx, code, slot = K.compact_rows(sim.bonds.indptr, sim.bonds.indices, sim.bonds.code,
                                               np.zeros(0, dtype=np.int64))
        self.rows = Bonds(ptr, idx, code)
        self.slot = slot
        self.dead_in_rows = 0
        self.alive_total = int(code.shape[0])

    def forces(self, bonds: bool = True):
        """The force of the current positions (set-up, and callers outside the step loop): contact,
        bonds with breaking (``bonds``: :meth:`bond_pass`), body force, group sums. The step loop does
        the same, fused."""
        sim = self.sim
        st = sim.state
        self.contact_pass()
        if bonds:
            self.bond_pass()
            st.s0, st.s0_new = st.s0_new, st.s0
        if sim.has_body_force:
            K.add_body_force(st.f, st.bforce)
        K.group_sums(st.f, sim.vol, st.fixed, sim.gptr, sim.gidx, st.internal)

    def contact_pass(self):
        """Set the state's forces to the contact force where it is on, else to zero (the first part of
        every force evaluation)."""
        sim = self.sim
        st = sim.state
        ct = sim._contact
        if sim.contact and ct.on:
            K.contact_forces(st.x, sim.x0, sim.vol, ct.cptr, ct.cidx, st.f, sim.c, sim.horizon, sim.lc)
        else:
            st.f[:] = 0.0

    def bond_pass(self):
        """Add the bond force densities to the state's forces, break, write the new critical stretch
        into ``s0_new`` (the separate kernels of the run's force path)."""
        sim = self.sim
        st = sim.state
        if not self.opt:
            K.bond_forces(st.x, sim.x0, sim.vol, sim.bonds.indptr, sim.bonds.indices,
                          sim.bonds.code, sim.ctab, sim.stab, st.s0, st.s0_new, st.f, sim.horizon,
                          sim.half_lc, sim.s00, sim.alpha, sim.bad, self.cand, track_min=True,
                          rtab=sim.rtab, bits=sim.vector_width)
            return
        rows = self.rows
        if sim.precision == "float32":
            np.subtract(st.x, sim.x0, out=self.u32, casting="unsafe")
            self.s032[:] = st.s0
            nb = K.bond_forces32(self.u32, self.x032, self.vol32, rows.indptr, rows.indices, rows.code,
                                 self.slot, sim.bonds.code, self.ctab32, sim.stab, st.s0, self.s032,
                                 st.s0_new, st.f, sim.horizon, sim.half_lc, sim.s00, sim.alpha,
                                 sim.bad, self.cand, bits=sim.vector_width)
        else:
            nb = K.bond_forces(st.x, sim.x0, sim.vol, rows.indptr, rows.indices, rows.code,
                               sim.ctab, sim.stab, st.s0, st.s0_new, st.f, sim.horizon, sim.half_lc,
                               sim.s00, sim.alpha, sim.bad, self.cand, self.slot, sim.bonds.code,
                               rtab=sim.rtab, bits=sim.vector_width, law=sim._law)
        self.dead_in_rows += nb

    def advance(self, nsteps: int) -> int:
        """Advance up to nsteps in the fused loop (``pdnet.kernels.ADVANCE``); returns the first bad point (or -1).

        The loop comes back to Python only to rebuild the contact list (a cKDTree query), then goes on
        with the same step.
        """
        sim = self.sim
        if sim.compact and (np.count_nonzero(sim.bonds.code) != self.alive_total - self.dead_in_rows
                             or self.dead_in_rows > 0.05 * max(self.alive_total, 1)):
            self.recompact()        # 5 % of the rows' bonds broken, or the state was restored
        rows = self.rows
        st = sim.state
        ct = sim._contact
        f32 = sim.precision == "float32"
        left = nsteps
        mid = False
        while True:
            loop = K.ADVANCE if sim._law is None else K.ADVANCE_LAW
            status, done, bad, st.work, on, check, swapped = loop[sim.vector_width](
                left, mid, st.step, st.work, sim._dtk, self.track_min, f32,
                S.Points(st.x, st.v, st.f, sim.x0, sim.vol, sim.rho, st.fixed, st.vfix, st.bforce, sim.has_body_force,
                         st.internal, sim.speed_limit, sim.bad),
                S.Groups(sim.gptr, sim.gidx),
                S.Rows(rows.indptr, rows.indices, rows.code, self.slot, sim.bonds.code),
                S.BondConstants(sim.ctab, sim.stab, sim.rtab, st.s0, st.s0_new, sim.horizon, sim.half_lc, sim.s00,
                                sim.alpha),
                S.Mirrors(self.u32, self.x032, self.vol32, self.ctab32, self.stab32, self.s032),
                S.ContactState(sim.contact, ct.auto, ct.on, ct.check_step, ct.cptr, ct.cidx, sim.c, sim.lc, ct.xbuild,
                               ct.rebuild_sq),
                S.Buffers(self.rowbuf, self.pbuf, self.gbuf, self.frames, self.vals),
                *(() if sim._law is None else (S.LawState(True, *sim._law),)))
            st.step += done
            left -= done
            ct.on = bool(on)
            ct.check_step = int(check)
            if swapped:
                st.s0, st.s0_new = st.s0_new, st.s0
            if status != K.STATUS_REBUILD_CONTACT:
                if self.opt:           # the rows' bonds broken since they were compacted
                    self.dead_in_rows = int(rows.code.shape[0] - np.count_nonzero(rows.code))
                return bad
            sim.rebuild_contact()
            mid = True


class HalfList(FusedLoop):
    """Each bond evaluated once (``bond_list="half"``, :mod:`pdnet.halfbonds`), the set-up force too
    (so a run compiles no kernel of the full list's force pass: 4.4 s less of a cold plate run)."""
    name = "half"

    def __init__(self, sim, fast_alpha0: bool = False):
        super().__init__(sim, fast_alpha0)
        self.build()

    def restored(self):
        self.build()

    def bond_pass(self):
        """:meth:`FusedLoop.bond_pass` with the half list's force pass (the codes written back to the
        simulation's bonds)."""
        sim = self.sim
        st = sim.state
        half_bond_forces(st.x, sim.x0, sim.vol, self.half, sim.ctab, sim.stab, st.s0, st.s0_new, st.f,
                         sim.horizon, sim.half_lc, sim.s00, sim.alpha, sim.bad, self.acc, sim.rtab)
        self.half.write_codes(sim.bonds, self.half_slots)

    def build(self):
        """The half list of the bonds as they are now (set-up, and after a state is restored)."""
        sim = self.sim
        self.half = half_bonds(sim.bonds, sim.x0)
        self.half_slots = self.half.code_slots(sim.bonds)
        self.acc = new_accumulator(sim.body.n)

    def advance(self, nsteps: int) -> int:
        """Advance up to nsteps with the half list (``bond_list="half"``): the step of the fused loop
        (half kick and drift; the contact list rebuilt where a point moved half its skin, the check of
        ``contact="auto"`` and the contact force; bond forces and breaking, body force, group sums, the
        drivers' power, half kick), one kernel after the other; the codes go back to ``bonds`` at the end."""
        sim = self.sim
        st = sim.state
        ct = sim._contact
        dt = sim._dtk
        first = sim.gidx[sim.gptr[:-1]]
        bad = -1
        for _ in range(nsteps):
            K.half_kick_drift(st.x, st.v, st.f, sim.rho, dt, st.fixed, st.vfix)
            if sim.contact:
                if K.max_displacement_sq(st.x, ct.xbuild) > ct.rebuild_sq:
                    sim.rebuild_contact()
                if ct.auto and st.step >= ct.check_step:
                    on, check = K.contact_check(st.x, st.v, sim.x0, ct.cptr, ct.cidx, sim.lc, self.rowbuf, dt,
                                                st.step)
                    ct.on, ct.check_step = bool(on), int(check)
            self.contact_pass()
            half_bond_forces(st.x, sim.x0, sim.vol, self.half, sim.ctab, sim.stab, st.s0, st.s0_new, st.f,
                             sim.horizon, sim.half_lc, sim.s00, sim.alpha, sim.bad, self.acc, sim.rtab)
            st.s0, st.s0_new = st.s0_new, st.s0
            if sim.has_body_force:
                K.add_body_force(st.f, st.bforce)
            K.group_sums(st.f, sim.vol, st.fixed, sim.gptr, sim.gidx, st.internal)
            p = -float(np.sum(st.internal * st.vfix[first] * st.fixed[first]))
            if sim.has_body_force:
                p += float(np.sum(sim.vol[:, None] * st.bforce * st.v))
            st.work += dt * p
            K.half_kick(st.v, st.f, sim.rho, dt, st.fixed, st.vfix, sim.speed_limit, sim.bad)
            st.step += 1
            hit = np.flatnonzero(sim.bad)
            if hit.size:
                bad = int(hit[0])
                break
        self.half.write_codes(sim.bonds, self.half_slots)
        return bad


def integrator(sim, bond_list: str, fast_alpha0: bool = False) -> FusedLoop:
    """The integrator of ``bond_list`` ("full": :class:`FusedLoop`, "half": :class:`HalfList`)."""
    return (HalfList if bond_list == "half" else FusedLoop)(sim, fast_alpha0)
