"""Numba kernels: pure functions over flat arrays (no dataclass enters here), in rooms by concept.

All arrays are in kernel units (LAMMPS ``micro``: pg, um, us; see :mod:`pdnet.units`). Every loop
over points gathers over the point's own CSR row of bonds, so there are no shared writes and the
summation order is fixed: results are bitwise identical for any number of threads.

Bond arrays (CSR over all points, each bond stored from both ends):

* ``indptr``  (N+1,) int64 -- row ``i`` is ``indptr[i]:indptr[i+1]``
* ``indices`` (B,)   int32 -- the partner j of each directed bond
* ``code``    (B,)   uint8 -- the bond's row in the family tables; 0 once broken

Bond families: a bond's constants are read from two small tables indexed by its code, ``ctab``
(micromodulus, kernel units) and ``stab`` (the family's critical stretch, ``inf`` when the family
has none of its own). Row 0 is the broken bond (``ctab[0] = 0``), so one byte per directed bond
holds both "intact" and "which family": a single-material body has codes 0/1 (the 0/1 flags of
LAMMPS' ``partner`` list), and up to 255 families cost no extra memory.

The reference length of a bond is recomputed from the reference positions ``x0`` (bitwise the
value LAMMPS stores at setup), which keeps the bond arrays at 5 bytes per directed bond; a body
with a bond table (:mod:`pdnet.bondtable`) reads it, and its c V_j, from the table's columns
``rtab`` instead (``length_table``).

The rooms, in the direction of their imports:

* :mod:`.bondlaw` -- the PMB bond: volume factor, stretch, force, breaking limit, order keys;
* :mod:`.rows` -- the row loops of every path, the one choice among them (:func:`rows.path_row`),
  the exact breaking pass;
* :mod:`.tabulated` -- tabulated bond laws (:class:`pdnet.law.Tabulated`) and their row loops;
* :mod:`.lengths` -- the bond table's kernels; :mod:`.contact` -- contact forces;
* :mod:`.integrate` -- kicks and drift; :mod:`.observables` -- sums, damage, energy, dt bound;
* :mod:`.passes` -- the separate force passes; :mod:`.adr` -- dynamic relaxation;
* :mod:`.step` -- the fused step loop (``ADVANCE``).

This package holds the public names of every room; a room's private names are reached in it.

Numba caches each compiled kernel on disk and checks only the file that defines it (its contents
in recent Numba, its modification time in older ones); a kernel that inlines a function of another
room would be read stale from the cache after that room changed. So, on import,
:func:`refresh_kernel_cache` compares a hash of every file with kernels (:data:`KERNEL_SOURCES`)
with the one of the last import, and where they differ removes the cached code of all of them
(Numba's index and data files, wherever Numba keeps them), so that Numba compiles them again.
"""
from __future__ import annotations

import hashlib
from pathlib import Path

_HERE = Path(__file__).resolve().parent

# every file that defines a Numba kernel or intrinsic (tests/pdnet/test_kernel_cache.py checks the list)
KERNEL_SOURCES = tuple(sorted(_HERE.glob("*.py"))) + (_HERE.parent / "halfbonds.py", _HERE.parent / "_target.py")
CACHE_STAMP = _HERE / "__pycache__" / "kernel-sources.sha256"


def _probe():
    """A function for Numba's cache locators to place the kernel files' caches by (they read a function's
    first line)."""


def _cache_folder(src: Path) -> Path:
    """Where Numba keeps the cache of the kernels defined in ``src``: the folder of its first cache
    locator that takes the file (``__pycache__`` beside it where Numba finds no locator list)."""
    from numba.core import caching
    for cls in getattr(getattr(caching, "_CacheImpl", None), "_locator_classes", ()):
        try:
            loc = cls.from_function(_probe, str(src))
        except Exception:               # (a locator for another kind of source: not this one)
            continue
        if loc is not None:
            return Path(loc.get_cache_path())
    return src.parent / "__pycache__"


def kernel_cache_files(sources=KERNEL_SOURCES) -> list[Path]:
    """The files of Numba's disk cache that hold compiled code of the kernels in ``sources``: each
    source's index (``.nbi``) and data (``.nbc``) files, in the folder where Numba's first cache
    locator that takes the file puts them (``__pycache__`` beside it, or ``NUMBA_CACHE_DIR``'s or the
    user's cache folder)."""
    files = []
    for src in map(Path, sources):
        folder = _cache_folder(src)
        if folder.is_dir():
            files += [p for p in folder.iterdir() if p.name.startswith(src.stem + ".") and p.suffix in (".nbi", ".nbc")]
    return files


def refresh_kernel_cache(sources=KERNEL_SOURCES, stamp: Path = CACHE_STAMP) -> bool:
    """Remove Numba's cached code of every kernel in ``sources`` (:func:`kernel_cache_files`) when
    their contents hash differently from ``stamp``'s, and write the new hash there; returns whether it
    did. Where the stamp cannot be written (a read-only install, which no one edits), nothing is
    done; a cache file that cannot be removed is left (Numba then writes beside it or not at all)."""
    h = hashlib.sha256()
    for p in sources:
        h.update(Path(p).name.encode() + b"\0" + Path(p).read_bytes() + b"\0")
    digest = h.hexdigest()
    try:
        if stamp.read_text() == digest:
            return False
    except OSError:
        pass
    try:
        stamp.parent.mkdir(exist_ok=True)
        stamp.write_text(digest)        # first: where no stamp can be kept, nothing is removed (at every import)
    except OSError:
        return False
    for p in kernel_cache_files(sources):
        try:
            p.unlink()
        except OSError:
            pass
    return True


refresh_kernel_cache()

from .adr import adr_damping, adr_norms, adr_step  # noqa: E402
from .bondlaw import NEAR_ZERO, bond_stretch, break_limit, from_order_key, order_key, reference_length, volume_factor  # noqa: E402
from .contact import CONTACT_REACH, contact_check, contact_distance, contact_forces  # noqa: E402
from .integrate import add_body_force, half_kick, half_kick_drift  # noqa: E402
from .lengths import bond_lengths_found, bond_table_rows  # noqa: E402
from .observables import (  # noqa: E402
    bond_stiffness_sums,
    damage,
    group_sums,
    law_strain_energy_density,
    linear_bond_forces,
    max_displacement_sq,
    pairwise_sum,
    stable_dt_points,
    strain_energy_density,
)
from .passes import NO_LENGTHS, bond_forces, bond_forces32  # noqa: E402
from .rows import FLOOR_ROWS, compact_rows, s0_floor  # noqa: E402
from .step import ADVANCE, ADVANCE_LAW, STATUS_BLOWUP, STATUS_DONE, STATUS_REBUILD_CONTACT  # noqa: E402
from .tabulated import LAW_BRITTLE, LAW_DAMAGE, LAW_PLASTIC, NO_LAW, law_phi  # noqa: E402

__all__ = ["ADVANCE", "ADVANCE_LAW", "CONTACT_REACH", "FLOOR_ROWS", "KERNEL_SOURCES", "LAW_BRITTLE", "LAW_DAMAGE",
           "LAW_PLASTIC", "NEAR_ZERO", "NO_LAW", "NO_LENGTHS", "STATUS_BLOWUP", "STATUS_DONE",
           "STATUS_REBUILD_CONTACT", "add_body_force", "adr_damping", "adr_norms", "adr_step", "bond_forces",
           "bond_forces32", "bond_lengths_found", "bond_stiffness_sums", "bond_stretch", "bond_table_rows",
           "break_limit", "compact_rows", "contact_check", "contact_distance", "contact_forces", "damage",
           "from_order_key",
           "group_sums", "half_kick", "half_kick_drift", "law_phi", "law_strain_energy_density",
           "linear_bond_forces", "max_displacement_sq", "order_key", "pairwise_sum", "reference_length",
           "kernel_cache_files", "refresh_kernel_cache", "s0_floor", "stable_dt_points", "strain_energy_density", "volume_factor"]
