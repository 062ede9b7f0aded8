"""The state of a running simulation: its dynamic arrays, in kernel units (pg, um, us).

A :class:`State` is what a checkpoint stores and what :meth:`pdnet.Simulation.set_state`
restores; everything else a simulation holds is derived from its body, material and boundary
conditions. The bond codes are the body's bond arrays themselves (``code`` is shared with
:class:`pdnet.bonds.Bonds`, not copied).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["State", "CHECKPOINT_ARRAYS", "LAW_ARRAYS"]

#: the arrays of a checkpoint besides the bond CSR (the run file layout of :mod:`pdnet.io.hdf5`)
CHECKPOINT_ARRAYS = ("x", "v", "f", "s0", "internal", "vfix", "fixed", "bforce")
#: the history of a body with a tabulated bond law, in its checkpoints too (per directed bond: the
#: largest stretch and its segment of the law; per point: whether its row holds such a bond)
LAW_ARRAYS = ("smax", "sseg", "hist")


@dataclass
class State:
    """The dynamic arrays of a simulation of N points, G driven groups and B directed bonds.

    x : (N, 3) float64 [um], positions
    v : (N, 3) float64 [um/us], velocities
    f : (N, 3) float64 [pg/(um^2 us^2)], force densities of the last step (prescribed components
        zeroed, as LAMMPS' ``fix setforce`` leaves them)
    s0 : (N,) float64, each point's critical stretch for the next step (inf: no intact bond)
    s0_new : (N,) float64, where the step writes the next s0 (swapped with ``s0`` every step)
    internal : (G, 3) float64 [pg um/us^2], the internal force on each driven group (sum V_i f_i);
        its negative is the driver's reaction
    vfix : (N, 3) float64 [um/us], prescribed velocities (0 where free)
    fixed : (N, 3) uint8, 1 where a component is prescribed
    bforce : (N, 3) float64 [pg/(um^2 us^2)], body force densities
    indptr : (N+1,) int64, indices : (B,) int32, code : (B,) uint8, the bonds (CSR) and each
        bond's code (its family; 0 once broken)
    step : int, steps done since set-up
    work : float [pg um^2/us^2], the work done on the body by the drivers and body forces
    smax : (B,) float64, sseg : (B,) int32, hist : (N,) uint8, a body with a tabulated bond law
        (:class:`pdnet.law.Tabulated`): each bond's largest stretch past its law's first node (0
        before), the segment of the law that holds it, and whether a point's row holds a bond past
        its first segment (shared with the kernels, as ``code``); None for every other body
    """

    x: np.ndarray
    v: np.ndarray
    f: np.ndarray
    s0: np.ndarray
    s0_new: np.ndarray
    internal: np.ndarray
    vfix: np.ndarray
    fixed: np.ndarray
    bforce: np.ndarray
    indptr: np.ndarray
    indices: np.ndarray
    code: np.ndarray
    step: int = 0
    work: float = 0.0
    smax: np.ndarray | None = None
    sseg: np.ndarray | None = None
    hist: np.ndarray | None = None

    def checkpoint(self) -> dict:
        """A copy of what a checkpoint stores: :data:`CHECKPOINT_ARRAYS`, the bond CSR, ``step`` and,
        for a body with a tabulated law, :data:`LAW_ARRAYS`."""
        names = CHECKPOINT_ARRAYS + (LAW_ARRAYS if self.smax is not None else ())
        st = {k: np.array(getattr(self, k)) for k in names}
        st["indptr"] = self.indptr.copy()
        st["indices"] = self.indices.copy()
        st["code"] = self.code.copy()
        st["step"] = self.step
        return st

    def restore(self, st: dict):
        """Write a checkpoint's arrays (from :meth:`checkpoint` or a run file) into these, in place.

        Shapes must match (the same body, boundary conditions and bonds); dtypes are converted. A
        body with a tabulated law needs its history (:data:`LAW_ARRAYS`); any other refuses one.
        """
        law = self.smax is not None
        if law and not all(k in st for k in LAW_ARRAYS):
            raise ValueError("the checkpoint has no bond history (smax, sseg, hist) for this body's tabulated "
                             "bond law: it was written for another material or by an older build")
        if not law and any(k in st for k in LAW_ARRAYS):
            raise ValueError("the checkpoint holds a tabulated bond law's history, and this simulation's "
                             "material has no tabulated law")
        for k in CHECKPOINT_ARRAYS + (LAW_ARRAYS if law else ()):
            cur = getattr(self, k)
            val = np.asarray(st[k], dtype=cur.dtype)
            if val.shape != cur.shape:
                raise ValueError(f"state array {k!r} has shape {val.shape}, this simulation {cur.shape}")
            cur[...] = val
        if st["indices"].shape != self.indices.shape:
            raise ValueError("the checkpoint's bond family does not match this simulation's")
        self.indptr[...] = st["indptr"]
        self.indices[...] = st["indices"]
        self.code[...] = st["code"]
        self.step = int(st["step"])
