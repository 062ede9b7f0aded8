"""Explicit dynamics: velocity Verlet with PMB bonds; :class:`Simulation` wires the engine's rooms.

The rooms: :mod:`pdnet.state` (the dynamic arrays), :mod:`pdnet.boundary` (prescribed velocities,
body forces), :mod:`pdnet.contact` (the contact list), :mod:`pdnet.timestep` (the stable time
step), :mod:`pdnet.kernels` (the step loop, fused in Numba: ``pdnet.kernels.ADVANCE``) and
:mod:`pdnet.observers` (series, run file, checkpoints, progress, energy audit, and their triggers).
The force path (float64 or float32, variable or constant s0, all or compacted rows) is chosen
once, when the simulation is built.

The time loop, one step (the order of LAMMPS' ``run`` with ``fix nve`` and
``fix setforce``, which compatibility mode relies on):

1. half kick and drift: ``v += dt/2 f/rho`` (constrained components are set to
   their prescribed velocity instead), ``x += dt v``;
2. forces: contact (if on), then bonds: force, breaking against the critical
   stretch of the previous step, new critical stretch;
3. body force added;
4. observers of the driven groups: the internal force on each group
   ``sum V_i f_i`` is stored, then the constrained force components are zeroed;
5. half kick ``v += dt/2 f/rho``; blow-up check.

The steps run fused between the steps an observer's trigger names; an output every N steps is
taken after step 5 of the steps 0, N, 2N, ... (step 0 is the state after setup) and after the
last step.
"""
from __future__ import annotations

import math
import os
import signal
import subprocess
import threading
import time as _time
import dataclasses
from dataclasses import dataclass

import numpy as np

from . import __version__
from . import _threads
from . import _convert as cv
from ._target import row_width
from .body import Body
from . import kernels as K
from .bonds import Bonds, find_bonds
from .bondtable import length_table as bond_length_table
from .boundary import BodyForce, Fixed, Velocity, boundary_arrays
from .contact import ContactList, contact_force_at
from .integrator import choose_bond_list, integrator
from .layout import Layout
from .material import PMB, Families
from .setup import check as check_setup, has_tabulated_law
from .ordering import PointOrder, morton_order
from .errors import BlowUpError, PDNetWarning
from .io.hdf5 import RunWriter
from .observers import (SERIES_KEYS, AnyOf, Checkpoint, EnergyAudit, Observer, Periodic, Progress, TimeSeries,
                        WallTime)
from .state import CHECKPOINT_ARRAYS, LAW_ARRAYS, State
from .timestep import choose_time_step
from .units import KERNEL_UNITS as KU

__all__ = ["Velocity", "Fixed", "BodyForce", "Simulation", "BlowUpError", "PDNetWarning", "RunResult"]


@dataclass
class RunResult:
    """What a run returns: the time series (SI) and where the run file is.

    ``series`` has ``step``, ``time`` [s], ``reaction`` (n_out, n_groups, 3) [N],
    ``kinetic_energy`` [J], ``strain_energy`` [J], ``broken_bonds`` (physical
    bonds), ``max_damage``; ``groups`` names the reaction columns.
    """

    series: dict
    groups: list
    path: str | None
    wall_time: float
    steps: int


#: the checkpoint arrays over points (mapped between the body's and the simulation's order)
_POINT_ARRAYS = tuple(k for k in CHECKPOINT_ARRAYS if k != "internal")


def _git_commit() -> str:
    here = os.path.dirname(os.path.abspath(__file__))
    try:
        out = subprocess.run(["git", "-C", here, "rev-parse", "HEAD"], capture_output=True,
                             text=True, timeout=5)
        if out.returncode == 0:
            return out.stdout.strip()
    except (OSError, subprocess.SubprocessError):
        pass
    return "unknown"


class _StopOnSignal:
    """While installed (main thread only), SIGINT and SIGTERM set ``received`` instead of
    stopping mid-step; a second signal stops at once (the default action)."""

    def __init__(self):
        self.received = None
        self._old = {}

    def _handle(self, signum, frame):
        self.received = signal.Signals(signum).name
        self.restore()

    def install(self):
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                self._old[sig] = signal.signal(sig, self._handle)
        self._before = dict(self._old)

    def pass_on(self):
        """A signal that came after the run's last stop (the run completed) goes on to the handler
        a caller installed before the run (``pdnet paper`` stops between two runs); Python's and
        the system's default handlers do not get it (a complete run is not interrupted)."""
        sig = getattr(signal, self.received or "", None)
        old = getattr(self, "_before", {}).get(sig)
        if sig is not None and callable(old) and old is not signal.default_int_handler:
            signal.raise_signal(sig)

    def restore(self):
        for sig, old in self._old.items():
            signal.signal(sig, old)
        self._old = {}


def _state_array(name: str, doc: str) -> property:
    """A Simulation attribute that is the state's array ``name``; assigning writes into it in place."""
    def get(self):
        return getattr(self.state, name)

    def set(self, value):
        getattr(self.state, name)[...] = value
    return property(get, set, doc=doc)


class _Run:
    """One call of :meth:`Simulation.run`: its first and last step, and the observables of the
    current step (computed once however many observers ask)."""

    def __init__(self, sim, start: int, end: int):
        self.sim = sim
        self.start = start
        self.end = end
        self._obs = None
        self._obs_step = None

    def observables(self) -> dict:
        if self._obs_step != self.sim.step:
            self._obs = self.sim.observe()
            self._obs_step = self.sim.step
        return self._obs


class Simulation:
    """A PMB body with boundary conditions, advanced by velocity Verlet.

    Parameters
    ----------
    body : Body, or a mat that carries its body, material and bonds (a
        :class:`pdnet.scenes.FibreMat`): ``Simulation(mat, boundary, ...)`` takes it whole, the
        second argument then being the boundary (``material`` and ``bonds`` are the mat's)
    material : PMB, or Families (each bond's constants from its family's row: give ``bonds`` with
        each bond's code, e.g. a fibre mat's; native mode, float64, no contact or volume factor)
    boundary : sequence of Velocity / BodyForce
    initial_velocity : (N, 3) [m/s] or None
        E.g. :func:`pdnet.scenes.linear_profile`; prescribed groups take their
        prescribed value whatever is given here.
    dt : float [s], "silling-askari", "power" or None
        None or "silling-askari": ``safety`` x the Silling-Askari bound. "power":
        ``safety`` x the von Neumann limit 2/omega_max of the linearised bonds
        (:mod:`pdnet.stability`, 1.3-2x larger on lattices; ``dt_critical`` holds
        it; the contact force is not in it). A float dt above the Silling-Askari
        bound warns (the bound is conservative by 1.3-2x on lattices, see docs).
    safety : float, default 0.8
    compat : "native" or "lammps"
        "lammps" reproduces LAMMPS pair peri/pmb (``../shared/lammps/PERI_SEMANTICS.md``):
        contact force on, volume factor from ``body.lattice_constant``, and the
        LAMMPS setup order (no bond term in the setup force, so no bond can break
        on step 1) unless ``setup_bonds=True`` (a deck with ``run 0`` first).
    contact : bool, "auto" or None
        The short-range contact force (None: on in LAMMPS mode only). "auto": the
        contact list is kept, but the contact pass runs only while a pair can be
        within its contact distance (checked from the smallest gap and the
        fastest point); the results are those of ``contact=True``.
    volume_correction : bool or None
        LAMMPS' linear partial-volume factor for bonds within lc/2 of the
        horizon (None: on when the body has a lattice constant).
    setup_bonds : bool or None
        Include the bond force in the setup force and start with s0 = s00
        (None: True natively, False in LAMMPS mode).
    seed : int or None
        Recorded in the run file (the core engine itself draws no random numbers).
    precision : "float64" (default) or "float32"
        "float32": the bond arithmetic and its gathers in single precision (the
        stretch without the cancellation of r - r0; integrator and observers stay
        float64). Changes results at ~1e-6 relative; see docs/tradeoffs.md.
    compact : bool, default False
        Drop broken bonds from the force loop (the rows are compacted when 5 %
        of the bonds in them are broken): a damaged body costs only its intact
        bonds. Changes the force sums' round-off (1e-16) only.

    fast_alpha0 : bool, default False
        With alpha = 0, a force loop that keeps no minimum stretch and gathers no
        s0 of the partners (s0 = s00 is constant). Same results up to the
        reassociation of the force sums (3e-17 relative); compaction and float32
        use it by themselves when alpha = 0.
    reorder : "morton" (default) or None
        The order of the points inside the simulation. "morton": the Z-order of the
        reference positions (:mod:`pdnet.ordering`), so that the bond loop's gathers of
        the partners stay in cache on large bodies; the bonds, groups and contact list
        are built in that order. None: the body's order. Everything a user sees is in the
        body's order either way: ``positions``, ``displacements``, ``velocities``,
        ``forces``, ``critical_stretch``, :meth:`damage`, :meth:`force_density_at`,
        :meth:`strain_energy_at`, run-file fields, :meth:`get_state` / :meth:`set_state`
        (checkpoints) and the point of a :class:`BlowUpError`; the reorder changes the
        results by the round-off of the force sums' order only. The kernel-unit arrays
        (``x``, ``v``, ``f``, ``x0``, ``vol``, ``s0``, ``fixed``, ``vfix``, ``bforce``,
        ``bonds``, :attr:`state`) are in the simulation's order: :attr:`point_order` maps
        them (``bonds`` given are copied, in that order where it is not theirs: breaking
        never writes into the caller's ``Bonds``).
    bond_list : "auto" (default), "full" or "half"
        "half": each bond evaluated once (:mod:`pdnet.halfbonds`: the pairs stored once, a
        slab-coloured reduction whose order does not depend on the thread count; a step loop in
        Python instead of the fused one, the bonds' codes copied back to ``bonds`` whenever the
        loop returns, for observers; 2.53 bytes per directed bond more; its own contact pass). Float64
        runs without compaction or a tabulated law only. "full": every bond from both ends, the fused
        step loop. "auto": the half list where it runs the simulation and its rows are long (at
        least 20 directed bonds per point and 100 000 in all: :func:`pdnet.integrator.choose_bond_list`;
        on an AVX2 CPU 2.2x the full list's speed at 389 bonds per point, natively and in the LAMMPS
        mode, 1.5x at 28, and no gain on a fibre mat's 8; docs/engine.md), else the full list.
        :attr:`bond_list` is the one taken, :attr:`bond_list_choice` why. The two agree to the
        round-off of the force sums' order.
    length_table : bool or None
        None (default): where the bonds have at most 255 distinct (family, reference length)
        pairs (a lattice), each pair gets a row of the bond table (:mod:`pdnet.bondtable`) and the
        float64 force loops read a bond's reference length (and c V) from it instead of recomputing
        it from both ends' reference positions (bitwise the same values: the same bonds break, the
        force sums agree to round-off; faster).
        False: always recompute. True: require the table (an error where it cannot be built).
        The bonds' codes in :attr:`bonds` are then table rows; :meth:`get_state`, run files and
        checkpoints hold the families as always (:attr:`bond_table` maps them).

    Every argument is checked, all together, before anything is built (:func:`pdnet.setup.check`:
    a bad value fails at once, before the neighbour search); :attr:`setup` is the checked
    :class:`pdnet.setup.Setup`, each default resolved.

    The vector width of the step loop and the separate force kernels (:attr:`vector_width`, bits) is
    chosen at set-up from the directed bonds per point (:func:`pdnet._target.row_width`: 512 on
    AVX-512 CPUs from 40 bonds per point, else 256; ``PDNET_VECTOR_WIDTH`` forces one); it changes
    the force sums' round-off only.
    """

    def __init__(self, body: Body, material: PMB | Families | None = None, boundary=(), *, initial_velocity=None,
                 dt: float | None = None, safety: float = 0.8, compat: str = "native",
                 contact: bool | None = None, volume_correction: bool | None = None,
                 setup_bonds: bool | None = None, seed: int | None = None, bonds: Bonds | None = None,
                 precision: str = "float64", compact: bool = False, fast_alpha0: bool = False,
                 reorder: str | None = "morton", bond_list: str = "auto", length_table: bool | None = None):
        s = check_setup(body, material, boundary, initial_velocity=initial_velocity, dt=dt, safety=safety,
                        compat=compat, contact=contact, volume_correction=volume_correction, setup_bonds=setup_bonds,
                        seed=seed, bonds=bonds, precision=precision, compact=compact, fast_alpha0=fast_alpha0,
                        reorder=reorder, bond_list=bond_list, length_table=length_table)
        self.setup = s
        body, material, boundary, bonds = s.body, s.material, s.boundary, s.bonds
        families = s.families
        self.body = body
        self.material = material
        self.compat = s.compat
        self.seed = s.seed
        self.contact = s.contact
        self.precision = s.precision
        self.compact = s.compact
        self.volume_correction = s.volume_correction
        self.setup_bonds = s.setup_bonds

        # ---- reference configuration in kernel units ----------------------------------
        n = body.n
        self.x0 = cv.length(body.positions)
        self.vol = cv.volume(body.volumes)
        self.rho = np.full(n, cv.density(material.density))
        self.lc = cv.length(body.lattice_constant) if body.lattice_constant else 0.0
        self.half_lc = 0.5 * self.lc if self.volume_correction else 0.0
        t0 = _time.perf_counter()
        if families:
            # every bond's constants from its family's row; no point-wise critical stretch
            ctab, stab = material.tables()
            self.ctab = cv.micromodulus(np.asarray(ctab))
            self.stab = np.asarray(stab, dtype=np.float64)
            self.c = float(self.ctab[1])
            self.s00 = np.inf
            self.alpha = 0.0
            self.bonds = bonds
            self.horizon = float(np.max(self.bonds.reference_lengths(self.x0), initial=0.0))
        else:
            self.c = cv.micromodulus(material.c)
            self.ctab = np.array([0.0, self.c])
            self.stab = np.array([np.inf, np.inf])      # the point-wise s0 governs
            self.horizon = cv.length(material.horizon)
            self.s00 = float(material.s00)
            self.alpha = float(material.alpha)
            self.bonds = bonds if bonds is not None else find_bonds(self.x0, self.horizon, body)
        self.neighbour_time = _time.perf_counter() - t0

        # ---- boundary conditions and the time step (in the body's order) -------------------
        bc = boundary_arrays(body, boundary)
        self.driven = bc.driven
        self.has_body_force = bool(np.any(bc.bforce))
        v = np.zeros((n, 3)) if s.initial_velocity is None else cv.velocity(s.initial_velocity)
        v[bc.fixed == 1] = bc.vfix[bc.fixed == 1]
        ts = choose_time_step(s.dt, s.safety, self.x0, self.vol, self.rho, self.bonds, self.ctab, self.horizon,
                              self.half_lc)
        self.dt, self.dt_bound, self.dt_critical = ts.dt, ts.dt_bound, ts.dt_critical

        # ---- the layout: the points' order inside the simulation, the bond table, the vector width ----
        point_order = None
        fixed, vfix, bforce, gidx = bc.fixed, bc.vfix, bc.bforce, bc.gidx
        order = morton_order(self.x0, self._morton_cell()) if s.reorder == "morton" else None
        if order is not None and np.any(order != np.arange(n)):      # (a body already in Z-order stays as is)
            po = PointOrder.from_order(order)
            point_order = po
            self.x0, self.vol, self.rho = po.to_sim(self.x0), po.to_sim(self.vol), po.to_sim(self.rho)
            self.bonds = po.permute_bonds(self.bonds)
            fixed, vfix, bforce, v = po.to_sim(fixed), po.to_sim(vfix), po.to_sim(bforce), po.to_sim(v)
            gidx = np.concatenate([po.indices_to_sim(gidx[a:b]) for a, b in zip(bc.gptr[:-1], bc.gptr[1:])]
                                  + [np.zeros(0, np.int64)])
        self.gptr = bc.gptr
        self.gidx = gidx
        if self.bonds is bonds:
            # the caller's bonds in the body's order (reorder=None, or a body already in Z-order): the
            # run writes the codes as bonds break, so it writes its own (the rows are only read)
            self.bonds = Bonds(bonds.indptr, bonds.indices, bonds.code.copy())

        # ---- the bond table: a row per (family, reference length) where the lengths are few ----
        bond_table = None
        if s.length_table is None or s.length_table:
            table = bond_length_table(self.x0, self.vol, self.bonds, self.ctab, self.stab) \
                if self.precision == "float64" else None
            if table is None and s.length_table:
                raise ValueError("length_table=True: the bonds have more than 255 (family, reference length) "
                                 "pairs or the points' volumes differ")
            if table is not None:
                self.bonds.code[...] = table.rows(self.x0, self.bonds, self.bonds.code)
                self.ctab, self.stab = table.ctab, table.stab
                bond_table = table
        # the bond loops' vector width, from the rows' length at set-up (pdnet._target): fixed for the run
        self.layout = Layout(point_order, bond_table, row_width(self.bonds.n_directed / max(n, 1)))
        self.rtab = K.NO_LENGTHS if self.bond_table is None else self.bond_table.rtab
        self._law = self._law_arrays()
        if families:
            self._codes0 = self.bonds.code.copy()      # each bond's row at set-up, for broken_bond_energy()
        self.state = State(x=self.x0.copy(), v=v, f=np.zeros((n, 3)), s0=np.full(n, np.inf),
                           s0_new=np.full(n, np.inf), internal=np.zeros((len(bc.driven), 3)), vfix=vfix,
                           fixed=fixed, bforce=bforce, indptr=self.bonds.indptr,
                           indices=self.bonds.indices, code=self.bonds.code,
                           **({} if self._law is None else dict(zip(LAW_ARRAYS, self._law[4:]))))
        self._dtk = cv.time(self.dt)
        if not families and material.dimension == 3:
            E = 1.5 * math.pi * self.c * self.horizon**4 / 18.0
            wave = math.sqrt(E / self.rho.min()) if E > 0 else 0.0
        else:
            wave = float(cv.velocity(material.wave_speed))
        self.speed_limit = 10.0 * (wave + float(np.abs(self.vfix).max(initial=0.0))
                                   + float(np.abs(self.v).max(initial=0.0))) + 1.0

        # ---- the force path, chosen once ----------------------------------------------
        self.bad = np.zeros(n, dtype=np.uint8)
        self._contact = ContactList(n, self.lc, self.horizon, s.contact_auto, self.x)
        self.bond_list, self.bond_list_choice = choose_bond_list(s, n, self.bonds.n_directed)
        self.integrator = integrator(self, self.bond_list, s.fast_alpha0)  # the force path and the step loop

        # ---- setup force ------------------------------------------------------------
        if self.contact:
            self.rebuild_contact()
        self.compute_forces(bonds=self.setup_bonds)
        self.wall_time = 0.0
        self.threads = None         # (Numba threads, why) of the last run (pdnet._threads)

    def _law_arrays(self):
        """``(kind, ptr, xs, ys, smax, sseg, hist)`` of the kernels' tabulated row (:func:`pdnet.kernels.tabulated._law_row`)
        when a family has a tabulated law, else None: per bond code (row of ``ctab``) the law's kind and
        nodes ``xs[ptr[r]:ptr[r + 1]]``, ``ys[...]``, per directed bond its largest stretch so far
        (zero at set-up) and the segment of its law that holds it (int32, from the law's first node; a
        hint of the table search, :func:`pdnet.kernels.tabulated._law_envelope`), and per point whether its row holds a bond past its first segment (zero at
        set-up). The first ``len(kind)`` entries of ``xs`` and ``ys`` are, per code, the end of
        its law's first segment and that segment's slope (inf and 1 for a brittle code): the row's
        linear pass reads them without a search. Only a body with a tabulated family carries these
        arrays; every other runs the PMB loops."""
        from .law import Brittle, Tabulated
        if not has_tabulated_law(self.material):
            return None
        laws = self.material.laws()
        fam = np.arange(len(self.ctab)) if self.bond_table is None else self.bond_table.family
        kind = np.zeros(len(fam), dtype=np.int64)
        first = [math.inf] * len(fam)
        slope = [1.0] * len(fam)
        ptr = [len(fam)]
        xs, ys = [], []
        for r, b in enumerate(fam):
            law = laws[int(b)] if b > 0 else None
            if isinstance(law, Tabulated):
                kind[r] = K.LAW_DAMAGE if law.unloading == "damage" else K.LAW_PLASTIC
                first[r], slope[r] = law.strain[1], law.phi[1] / law.strain[1]
                xs.extend(law.strain)
                ys.extend(law.phi)
            elif not (law is None or isinstance(law, Brittle)):
                raise TypeError(f"the engine has no kernel for the bond law {type(law).__name__}")
            ptr.append(len(fam) + len(xs))
        return (kind, np.asarray(ptr, dtype=np.int64), np.asarray(first + xs, dtype=np.float64),
                np.asarray(slope + ys, dtype=np.float64), np.zeros(self.bonds.n_directed),
                np.zeros(self.bonds.n_directed, dtype=np.int32), np.zeros(self.body.n, dtype=np.uint8))

    @property
    def bond_max_stretch(self) -> np.ndarray | None:
        """The largest stretch each directed bond has reached (B,), in the simulation's bond order, for a
        body with a tabulated law (its irreversibility); None for every other body. Kept from the law's
        first node on: a bond that has stayed on its law's first segment (linear both ways, no history)
        reads 0, as does a bond of a brittle family. A read-only view: the step's rows keep it."""
        if self._law is None:
            return None
        view = self._law[4].view()
        view.flags.writeable = False
        return view

    # ------------------------------------------------------------------ state
    # the state's arrays, by their names (assigning to one writes into the state's array)
    x = _state_array("x", "Positions (N, 3), kernel units [um] (the simulation's point order).")
    v = _state_array("v", "Velocities (N, 3), kernel units [um/us] (the simulation's point order).")
    f = _state_array("f", "Force densities (N, 3) of the last step, kernel units (the simulation's point order).")
    s0 = _state_array("s0", "Critical stretch (N,) of each point for the next step (the simulation's point order).")
    s0_new = _state_array("s0_new", "Where the next step writes s0 (N,) (the simulation's point order).")
    internal = _state_array("internal", "Internal force (G, 3) on each driven group, kernel units.")
    vfix = _state_array("vfix", "Prescribed velocities (N, 3), kernel units (the simulation's point order).")
    fixed = _state_array("fixed", "(N, 3) uint8: 1 where a component is prescribed (the simulation's point order).")
    bforce = _state_array("bforce", "Body force densities (N, 3), kernel units (the simulation's point order).")

    @property
    def step(self) -> int:
        """Steps done since set-up."""
        return self.state.step

    @step.setter
    def step(self, value: int):
        self.state.step = int(value)

    @property
    def _work(self) -> float:
        return self.state.work

    @_work.setter
    def _work(self, value: float):
        self.state.work = value

    # ------------------------------------------------------------------ point order
    def _morton_cell(self) -> float:
        """The cell of the Morton key [um]: the point spacing (cube root of the median volume), at most
        the horizon."""
        spacing = float(np.median(self.vol)) ** (1.0 / 3.0)
        return min(spacing, self.horizon) if self.horizon > 0 else spacing

    @property
    def point_order(self):
        """The points' order inside the simulation (:class:`pdnet.ordering.PointOrder`; None: the
        body's order): :attr:`layout`'s."""
        return self.layout.point_order

    @property
    def bond_table(self):
        """The bond table whose rows the codes of :attr:`bonds` name (:class:`pdnet.bondtable.BondTable`;
        None: the codes are the families): :attr:`layout`'s."""
        return self.layout.bond_table

    @property
    def vector_width(self) -> int:
        """The bits of the bond loops' vectors (256 or 512; :func:`pdnet._target.row_width`): :attr:`layout`'s.
        Setting it makes the next runs use that width (it changes the force sums' round-off only)."""
        return self.layout.vector_width

    @vector_width.setter
    def vector_width(self, bits: int):
        if bits not in (256, 512):
            raise ValueError(f"vector_width must be 256 or 512 (bits), got {bits!r}")
        self.layout = dataclasses.replace(self.layout, vector_width=int(bits))

    def to_body_order(self, a: np.ndarray) -> np.ndarray:
        """A per-point array from the simulation's order to the body's (``a`` itself without a reorder)."""
        return self.layout.to_body(a)

    def to_sim_order(self, a: np.ndarray) -> np.ndarray:
        """A per-point array from the body's order to the simulation's (``a`` itself without a reorder)."""
        return self.layout.to_sim(a)

    def body_index(self, k):
        """The body's index of the simulation's point(s) ``k`` (the same without a reorder)."""
        return self.layout.body_index(k)

    def _first_bad_point(self, bad: int) -> int:
        """The body's index of the first (in the body's order) point the step loop flagged bad."""
        if self.point_order is None:
            return int(bad)
        return int(self.body_index(np.flatnonzero(self.bad) if self.bad[bad] else np.array([bad])).min())

    def compute_forces(self, bonds: bool = True):
        """The force of the current positions, as the step would compute it: contact, the bonds with
        breaking (``bonds``: bonds past their limit break, the critical stretch is updated), body
        force, group sums (:meth:`reactions`). For positions set by hand (``sim.x``, kernel units)
        between runs; the next run starts from this force (:meth:`FusedLoop.forces
        <pdnet.integrator.FusedLoop.forces>`)."""
        self.integrator.forces(bonds)

    @property
    def dt_kernel(self) -> float:
        """The time step in kernel units [us] (:attr:`dt` is in seconds)."""
        return self._dtk

    @property
    def contact_list(self):
        """The contact list (:class:`pdnet.contact.ContactList`: its pairs, the positions of its last
        build, whether the contact pass is on); its arrays are empty where the body has no contact."""
        return self._contact

    def rebuild_contact(self):
        """Rebuild the contact list from the current positions (the step does it when a point has moved
        more than half the list's skin since the last build)."""
        self._contact.build(self.x, self.step)

    # ------------------------------------------------------------------ internals
    def _advance(self, nsteps: int) -> int:
        """Advance up to nsteps (the integrator's step loop); returns the first bad point (or -1)."""
        return self.integrator.advance(nsteps)

    # ------------------------------------------------------------------ observers
    @property
    def time(self) -> float:
        """Simulated time [s]."""
        return self.step * self.dt

    @property
    def positions(self) -> np.ndarray:
        """Current positions (N, 3) [m]."""
        return self.to_body_order(self.x * KU.length)

    @property
    def displacements(self) -> np.ndarray:
        """u = x - X (N, 3) [m]."""
        return self.to_body_order((self.x - self.x0) * KU.length)

    @property
    def velocities(self) -> np.ndarray:
        """(N, 3) [m/s]."""
        return self.to_body_order(self.v * KU.velocity)

    @property
    def forces(self) -> np.ndarray:
        """Force densities after the last step (N, 3) [N/m^3] (constrained components zeroed)."""
        return self.to_body_order(self.f * KU.force_density)

    @property
    def critical_stretch(self) -> np.ndarray:
        """s0 of each point for the next step (inf for a point without intact bonds)."""
        return self.s0.copy() if self.point_order is None else self.to_body_order(self.s0)

    def force_density_at(self, positions) -> np.ndarray:
        """Internal force density (N, 3) [N/m^3] at the given positions [m], state untouched.

        Bonds intact now stay intact (no breaking is evaluated); contact is
        included when it is on; boundary conditions and body forces are not.
        """
        xk = cv.length(np.asarray(positions, dtype=float)) if not isinstance(positions, str) else None
        if xk is None or xk.shape != self.x.shape:
            raise ValueError(f"positions must have shape {self.x.shape}")
        xk = self.to_sim_order(xk)
        f = np.zeros_like(xk)
        if self.contact:
            contact_force_at(xk, self.x0, self.vol, self.c, self.horizon, self.lc, f)
        inf = np.full(self.body.n, np.inf)
        K.bond_forces(xk, self.x0, self.vol, self.bonds.indptr, self.bonds.indices,
                      self.bonds.code.copy(), self.ctab, np.full_like(self.stab, np.inf), inf,
                      np.empty(self.body.n), f, self.horizon, self.half_lc, self.s00, self.alpha,
                      np.zeros(self.body.n, np.uint8), bits=self.vector_width,
                      law=None if self._law is None else (*self._law[:4], *(a.copy() for a in self._law[4:])))
        return self.to_body_order(f * KU.force_density)

    def strain_energy_at(self, positions) -> np.ndarray:
        """Strain energy density W_i (N,) [J/m^3] at the given positions [m], state untouched."""
        xk = cv.length(np.asarray(positions, dtype=float))
        if xk.shape != self.x.shape:
            raise ValueError(f"positions must have shape {self.x.shape}")
        xk = self.to_sim_order(xk)
        w = np.empty(self.body.n)
        K.strain_energy_density(xk, self.x0, self.vol, self.bonds.indptr, self.bonds.indices,
                                      self.bonds.code, self.ctab, self.horizon, self.half_lc, w)
        return self.to_body_order(w * (KU.energy / KU.volume))

    def damage(self) -> np.ndarray:
        """phi_i = 1 - sum_intact V_j / sum_all V_j, (N,)."""
        out = np.empty(self.body.n)
        K.damage(self.vol, self.bonds.indptr, self.bonds.indices, self.bonds.code, out)
        return self.to_body_order(out)

    def reactions(self) -> np.ndarray:
        """(n_groups, 3) [N]: the force each driven group's driver applies (-internal force)."""
        return -self.internal * KU.force

    def kinetic_energy(self) -> float:
        """sum 1/2 rho V |v|^2 [J]."""
        return float(0.5 * np.sum(self.rho * self.vol * np.einsum("ij,ij->i", self.v, self.v))) * KU.energy

    def strain_energy(self) -> float:
        """sum_i V_i W_i with W_i = 1/4 sum_j c nu s^2 |xi| V_j [J]; for a body with a tabulated law, the
        energy its bonds would give back (:meth:`_law_strain_energy`)."""
        if self._law is not None:
            return self._law_strain_energy()
        w = np.empty(self.body.n)
        K.strain_energy_density(self.x, self.x0, self.vol, self.bonds.indptr, self.bonds.indices,
                                      self.bonds.code, self.ctab, self.horizon, self.half_lc, w)
        return float(np.dot(w, self.vol)) * KU.energy

    def _law_strain_energy(self) -> float:
        """The recoverable energy of a body with a tabulated law [J] (:func:`pdnet.kernels.law_strain_energy_density`:
        per intact bond the energy of its law's unloading path from where it stands, brittle rows as PMB)."""
        kind, ptr, xs, ys, smax, sseg, _ = self._law
        w = np.empty(self.body.n)
        K.law_strain_energy_density(self.x, self.x0, self.vol, self.bonds.indptr, self.bonds.indices,
                                    self.bonds.code, self.ctab, self.horizon, self.half_lc, kind, ptr, xs, ys,
                                    smax, sseg, w)
        return float(np.dot(w, self.vol)) * KU.energy

    def broken_bonds(self) -> int:
        """Number of broken physical bonds."""
        return int((self.bonds.n_directed - np.count_nonzero(self.bonds.code)) // 2)

    def broken_bond_energy(self) -> float:
        """The energy the broken bonds held at their critical stretch [J] (bond families only).

        ``sum over broken bonds of 1/2 c_b s0_b^2 |xi| V_i V_j``: what a brittle PD bond takes away
        when it breaks at its family's ``s0`` (the dissipated energy of a fracture).
        """
        if not isinstance(self.material, Families):
            raise ValueError("broken_bond_energy: defined for bodies with bond families (pdnet.Families)")
        gone = np.flatnonzero((self._codes0 != 0) & (self.bonds.code == 0))
        if gone.size == 0:
            return 0.0
        rows = self.bonds.rows()[gone]
        j = self.bonds.indices[gone].astype(np.int64)
        L = np.linalg.norm(self.x0[j] - self.x0[rows], axis=1)
        fam = self._codes0[gone]
        e = 0.25 * self.ctab[fam] * self.stab[fam] ** 2 * L * self.vol[rows] * self.vol[j]   # 1/2 per copy
        if self._law is not None:       # a tabulated row: the work of its law to the break, int phi ds
            kind, ptr, xs, ys = self._law[:4]
            tab = kind[fam] != K.LAW_BRITTLE
            w = np.array([float(np.sum(0.5 * (ys[ptr[r] + 1:ptr[r + 1]] + ys[ptr[r]:ptr[r + 1] - 1])
                                       * np.diff(xs[ptr[r]:ptr[r + 1]]))) for r in fam[tab]])
            e[tab] = 0.5 * self.ctab[fam[tab]] * w * L[tab] * self.vol[rows[tab]] * self.vol[j[tab]]
        return float(e.sum()) * KU.energy

    def observe(self) -> dict:
        """The observables of the current state (SI)."""
        dmg = self.damage()
        return {"step": self.step, "time": self.time, "reaction": self.reactions(),
                "kinetic_energy": self.kinetic_energy(), "strain_energy": self.strain_energy(),
                "broken_bonds": self.broken_bonds(), "max_damage": float(dmg.max()),
                "_damage": dmg}

    # ------------------------------------------------------------------ run
    def run(self, *, steps: int | None = None, t_end: float | None = None, observers=None,
            output: str | None = None, every: int | None = None, fields_every: int = 0,
            fields=("displacement", "velocity", "damage"), progress: bool | None = None,
            checkpoint_every: int = 0, checkpoint_minutes: float | None = None, scene_text: str | None = None,
            overwrite: bool = False, _writer=None) -> RunResult:
        """Advance ``steps`` steps (or until ``t_end`` [s]) with observers attached.

        ``observers``: a list of :mod:`pdnet.observers` (time series, run file, checkpoints,
        progress, energy audit), each acting where its trigger fires; the loop runs fused in Numba
        between the steps the triggers name (see :mod:`pdnet.observers` for the order of a stop).
        Without ``observers``, the keywords build them:

        every : the time series (and the energy audit) at the steps that are multiples of
            ``every`` (default 100) and at the first and last step of the run.
        output : HDF5 run file (see :mod:`pdnet.io.hdf5`) or None.
        fields_every : snapshot interval of ``fields`` in steps (0: none), at the series' steps.
        checkpoint_every, checkpoint_minutes : write the full state into the run
            file every N steps and/or every M minutes of wall time (at the next
            series step), so that :func:`pdnet.protocols.resume` can continue it
            bit for bit. ``scene_text`` (the scene TOML) is stored for ``pdnet run --resume``.
        progress : a progress bar (None: when stderr is a terminal and the run is long).
        overwrite : replace an existing ``output`` (or its XDMF sidecar); without it an existing
            file is refused. The new run is written to ``output + ".part"`` and renamed over the
            old file only when it is complete; a run that stops stays there (resumable with
            :func:`pdnet.protocols.resume`, which renames it when it completes).

        Raises :class:`BlowUpError` on non-finite or runaway values, after closing
        the file with what was written (status ``failed``). SIGINT and SIGTERM stop the run
        at the next stop of the loop (in the main thread): a checkpoint is written where
        checkpoints were asked for, the file is marked ``interrupted`` (resumable) and
        :class:`KeyboardInterrupt` is raised. The file is marked ``complete`` only when the
        requested end was reached.
        """
        if (steps is None) == (t_end is None):
            raise ValueError("give exactly one of steps and t_end")
        if steps is None:
            if not (math.isfinite(t_end) and t_end >= 0):
                raise ValueError(f"t_end must be >= 0, got {t_end!r}")
            steps = int(round(t_end / self.dt))
        if int(steps) != steps or steps < 0:
            raise ValueError(f"steps must be a non-negative integer, got {steps!r}")
        steps = int(steps)
        if self.step + steps >= 2**62:          # the step counters are 64-bit integers
            raise ValueError(f"steps = {steps} is more than the 2**62 steps a run can count")
        if observers is None:
            observers = self._keyword_observers(steps, output, 100 if every is None else every, fields_every,
                                                fields, progress, checkpoint_every, checkpoint_minutes,
                                                scene_text, overwrite, _writer)
        elif (output, every, fields_every, progress, checkpoint_every, checkpoint_minutes, _writer) != (
                None, None, 0, None, 0, None, None):
            raise ValueError("give either observers=[...] or the keywords output/every/fields_every/"
                             "checkpoint_every/checkpoint_minutes/progress, not both")
        else:
            observers = list(observers)
        for ob in observers:
            if not isinstance(ob, Observer):
                raise TypeError(f"observers: {ob!r} is not a pdnet.observers.Observer")
        run = _Run(self, self.step, self.step + steps)
        t0 = _time.perf_counter()
        stop_signal = _StopOnSignal()
        status, message = "incomplete", ""
        threads = _threads.ForRun(self.bonds.n_directed)     # chosen now, set for the run, restored after
        try:
            self.threads = threads.set()
            stop_signal.install()
            for ob in observers:
                ob.attach(self, run)
            self._observe(observers, run)
            while self.step < run.end:
                stop = run.end
                for ob in observers:
                    nxt = ob.trigger.next(self.step) if ob.trigger is not None else None
                    if nxt is not None and nxt < stop:
                        stop = nxt
                before = self.step
                bad = self._advance(stop - self.step)
                for ob in observers:
                    ob.advanced(self, self.step - before)
                if bad >= 0:
                    bad = self._first_bad_point(bad)
                    raise BlowUpError(
                        f"blow-up at step {self.step} (t = {self.time:.6g} s): point {bad} at "
                        f"{self.positions[bad].tolist()} m has a non-finite force or a speed "
                        f"above {self.speed_limit:.3g} m/s (dt = {self.dt:.4g} s, stable bound "
                        f"{self.dt_bound:.4g} s)", self.step, self.time, bad)
                self._observe(observers, run)
                if stop_signal.received and self.step < run.end:
                    for ob in observers:
                        ob.interrupt(self)
                    status = "interrupted"
                    message = f"stopped by {stop_signal.received} at step {self.step} of {run.end}"
                    raise KeyboardInterrupt(f"{stop_signal.received} at step {self.step}")
            status = "complete"
        except BlowUpError as e:
            status, message = "failed", str(e).removeprefix("blow-up at ")
            e.path = next((ob.path for ob in observers if getattr(ob, "path", None)), None)
            raise
        finally:
            self.wall_time += _time.perf_counter() - t0
            threads.restore()
            try:
                for ob in observers:        # a signal while the files close is held until they are
                    ob.close(self, status, message, self.wall_time)
            finally:
                stop_signal.restore()
        if status == "complete" and stop_signal.received:
            stop_signal.pass_on()
        series = next((ob.result() for ob in observers if isinstance(ob, TimeSeries)),
                      {k: np.zeros(0) for k in SERIES_KEYS})
        path = next((ob.path for ob in observers if getattr(ob, "path", None)), None)
        return RunResult(series, list(self.driven), path, self.wall_time, steps)

    def _observe(self, observers, run):
        """Call the observers whose trigger fires at this step, in the order of the list."""
        for ob in observers:
            if ob.fires(self.step, run):
                ob.observe(self, run)

    def _keyword_observers(self, steps, output, every, fields_every, fields, progress, checkpoint_every,
                           checkpoint_minutes, scene_text, overwrite, writer):
        """The observers of the keyword form of :meth:`run` (the file layout of :mod:`pdnet.io.hdf5`)."""
        if int(every) != every or every < 1:
            raise ValueError(f"every must be a positive integer, got {every!r}")
        if int(fields_every) != fields_every or fields_every < 0:
            raise ValueError(f"fields_every must be a non-negative integer, got {fields_every!r}")
        if int(checkpoint_every) != checkpoint_every or checkpoint_every < 0:
            raise ValueError(f"checkpoint_every must be a non-negative integer, got {checkpoint_every!r}")
        if checkpoint_minutes is not None and not (checkpoint_minutes > 0):
            raise ValueError(f"checkpoint_minutes must be > 0, got {checkpoint_minutes!r}")
        unknown = set(fields) - {"displacement", "velocity", "damage", "force"}
        if unknown:
            raise ValueError(f"unknown field(s) {sorted(unknown)}; known: displacement, velocity, damage, force")
        checkpointing = bool(checkpoint_every) or checkpoint_minutes is not None
        resumed = writer is not None
        if writer is None and output is not None:
            writer = RunWriter(output, self, fields=tuple(fields) if fields_every else (),
                               checkpoints=checkpointing, overwrite=overwrite,
                               run_options={"end_step": self.step + steps, "every": every,
                                            "fields_every": fields_every, "fields": list(fields),
                                            "checkpoint_every": checkpoint_every,
                                            "checkpoint_minutes": checkpoint_minutes or 0.0},
                               scene_text=scene_text)
        if checkpointing and writer is None:
            raise ValueError("checkpoints need an output run file")
        series_steps = Periodic(every)
        observers = []
        if progress is None:
            progress = os.isatty(2) and steps >= 10 * every
        if progress:
            observers.append(Progress())
        # a resumed run's first step is in its file already; its energy budget starts at the next record
        observers.append(TimeSeries(series_steps, writer=writer, fields_every=fields_every, at_start=not resumed))
        observers.append(EnergyAudit(series_steps, at_start=not resumed))
        if checkpointing:
            observers.append(Checkpoint(writer, AnyOf(
                Periodic(checkpoint_every) if checkpoint_every else None,
                WallTime(checkpoint_minutes, gate=series_steps) if checkpoint_minutes is not None else None)))
        return observers

    # ------------------------------------------------------------------ checkpoints
    #: the arrays that make up the full dynamic state (everything a resumed run needs), besides the bonds
    STATE_ARRAYS = CHECKPOINT_ARRAYS

    def get_state(self) -> dict:
        """The full dynamic state (kernel units) as a dict of arrays + ``step`` (a copy; the checkpoint
        layout of the run file, see :meth:`pdnet.state.State.checkpoint`; with a tabulated bond law,
        the bonds' history too), in the body's point order (its bonds as the body's CSR), whatever the
        simulation's order."""
        st = self.state.checkpoint()
        if self.bond_table is not None:
            st["code"] = self.bond_table.families(st["code"])
        po = self.point_order
        if po is not None:
            for k in _POINT_ARRAYS + (("hist",) if "hist" in st else ()):
                st[k] = po.to_body(st[k])
            inv = po.inverse()
            sim_bonds = Bonds(st["indptr"], st["indices"], st["code"])
            slot = inv.bond_slots(sim_bonds)
            b = inv.permute_bonds(sim_bonds, slot)
            st["indptr"], st["indices"], st["code"] = b.indptr, b.indices, b.code
            for k in ("smax", "sseg"):
                if k in st:
                    st[k] = st[k][slot]
        return st

    def set_state(self, st):
        """Restore a state from :meth:`get_state` or a run file's checkpoint (the body's order), or a
        :class:`State` (the simulation's order, e.g. another simulation's :attr:`state`), for the same
        body, material, boundary conditions and bonds."""
        from_state = isinstance(st, State)
        if from_state:
            st = st.checkpoint()
        elif self.point_order is not None:
            po = self.point_order
            st = dict(st)
            for k in _POINT_ARRAYS:
                a = np.asarray(st[k])
                if a.shape[:1] != (self.body.n,):
                    raise ValueError(f"state array {k!r} has shape {a.shape}, this simulation "
                                     f"{getattr(self.state, k).shape}")
                st[k] = po.to_sim(a)
            if (np.shape(st["indices"]) != self.bonds.indices.shape
                    or np.shape(st["indptr"]) != self.bonds.indptr.shape):
                raise ValueError("the checkpoint's bond family does not match this simulation's")
            body_bonds = Bonds(np.asarray(st["indptr"], dtype=np.int64), np.asarray(st["indices"]),
                               np.asarray(st["code"], dtype=np.uint8))
            slot = po.bond_slots(body_bonds)
            b = po.permute_bonds(body_bonds, slot)
            if not (np.array_equal(b.indptr, self.bonds.indptr) and np.array_equal(b.indices, self.bonds.indices)):
                raise ValueError("the checkpoint's bonds are not this simulation's (another body or horizon)")
            st["indptr"], st["indices"], st["code"] = b.indptr, b.indices, b.code
            for k, n in (("hist", self.body.n), ("smax", slot.shape[0]), ("sseg", slot.shape[0])):
                if k in st:
                    a = np.asarray(st[k])
                    if a.shape != (n,):
                        raise ValueError(f"state array {k!r} has shape {a.shape}, this simulation ({n},)")
                    st[k] = po.to_sim(a) if k == "hist" else a[slot]
        if self.bond_table is not None and not from_state:
            if np.shape(st["indices"]) != self.bonds.indices.shape:
                raise ValueError("the checkpoint's bond family does not match this simulation's")
            st = dict(st)
            st["code"] = self.bond_table.rows(self.x0, Bonds(np.asarray(st["indptr"], dtype=np.int64),
                                                             np.asarray(st["indices"]), np.asarray(st["code"])),
                                               np.asarray(st["code"], dtype=np.uint8))
        self.state.restore(st)
        self.has_body_force = bool(np.any(self.bforce))
        if self.contact:
            self.rebuild_contact()
        self.integrator.restored()

    @property
    def work_done_kernel(self) -> float:
        """The work done on the body by the drivers and body forces since set-up, kernel units
        (summed every step in the fused loop; the energy audit's budget)."""
        return self._work

    def threads_used(self) -> tuple[int, str]:
        """(Numba threads, why) of the last run, or of the run that would start now
        (:mod:`pdnet._threads`: chosen from the free cores unless the user fixed the count)."""
        if self.threads is not None:
            return self.threads
        return _threads.choose(self.bonds.n_directed)

    def provenance(self) -> dict:
        """Version, git commit, threads, seed, modes: what the run file records."""
        return {"version": __version__, "git_commit": _git_commit(),
                "threads": self.threads_used()[0], "threads_choice": self.threads_used()[1],
                "seed": -1 if self.seed is None else int(self.seed),
                "compat": self.compat, "contact": int(self.contact),
                "volume_correction": int(self.volume_correction), "setup_bonds": int(self.setup_bonds),
                "dt": self.dt, "dt_bound": self.dt_bound,
                "bond_list": self.bond_list, "bond_list_choice": self.bond_list_choice, "force_path": self.force_path, "vector_width": int(self.vector_width),
                "precision": self.precision, "bond_table": int(self.bond_table is not None)}

    @property
    def force_path(self) -> str:
        """The force path the run takes (:data:`pdnet.kernels.paths.PATHS`): "law" (a tabulated bond
        law), "float32", "track_min" (variable s0, float64) or "const" (constant s0, float64)."""
        from .kernels.paths import path_name
        return path_name(self._law is not None, self.precision == "float32", self.integrator.track_min)
