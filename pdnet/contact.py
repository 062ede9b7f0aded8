"""LAMMPS' short-range contact force: the contact list and when it is rebuilt or checked.

The force itself (``f_i += -(15 c V (r - d)/delta) (x_i - x_j)/r`` for ``r < d_ij``,
``d_ij = min(0.9 |xi|, 1.35 lc)``) is a kernel (:func:`pdnet.kernels.contact_forces`, and the
contact pass of ``pdnet.kernels.ADVANCE``). Here: the list of candidate pairs (within
``1.35 lc + skin``, a cKDTree query), rebuilt when a point has moved more than half the skin
since the last build; and, with ``contact="auto"``, whether the pass runs at all: the step loop
checks the smallest gap against the fastest point and skips the pass for a quarter of the steps
closing the gap would take (at most 50 steps).
"""
from __future__ import annotations

import numpy as np

from . import kernels as K
from .bonds import csr_from_pairs, pair_list

__all__ = ["ContactList", "contact_force_at"]


class ContactList:
    """The contact list of a body of ``n`` points (kernel units).

    cptr : (N+1,) int64 and cidx : (pairs,) int32, the candidate partners of each point (CSR)
    xbuild : (N, 3) the positions at the last build; skin: the list's margin (lc, or delta/10)
    auto : the pass runs only while a pair can be in contact (``on``), checked at ``check_step``
    """

    def __init__(self, n: int, lc: float, horizon: float, auto: bool, x):
        self.lc = lc
        self.skin = lc if lc > 0 else 0.1 * horizon
        self.auto = bool(auto)
        self.on = True
        self.check_step = 0
        self.cptr = np.zeros(n + 1, dtype=np.int64)
        self.cidx = np.zeros(0, dtype=np.int32)
        self.xbuild = x.copy()

    @property
    def rebuild_sq(self) -> float:
        """The squared displacement since the last build above which the list is rebuilt."""
        return (0.5 * self.skin) ** 2

    def build(self, x, step: int):
        """Rebuild the list from positions ``x``; the auto check runs again at this step."""
        pairs = pair_list(x, K.CONTACT_REACH * self.lc + self.skin)
        self.cptr, self.cidx = csr_from_pairs(x.shape[0], pairs)
        self.xbuild = x.copy()
        self.check_step = step


def contact_force_at(x, x0, vol, c, horizon, lc, f):
    """Set ``f`` to the contact force density at positions ``x`` (a list of its own, no skin)."""
    cptr, cidx = csr_from_pairs(x.shape[0], pair_list(x, K.CONTACT_REACH * lc))
    K.contact_forces(x, x0, vol, cptr, cidx, f, c, horizon, lc)
