"""A scene as a LAMMPS ``pair peri/pmb`` input: a data file and a deck that LAMMPS runs with MPI.

What the files reproduce is pdnet's LAMMPS mode (``compat="lammps"``, see docs/lammps.md):

- ``data.peri``: ``atom_style peri`` atoms (id = pdnet index + 1, type, volume, density, x, y, z)
  and their initial velocities, in ``units micro`` with the very doubles pdnet's kernels use;
- ``in.pdnet``: ``pair_coeff * * c delta s00 alpha``, the lattice spacing, the pre-cracks, the
  driven groups (``fix setforce`` + ``fix nve``), the time step and the number of steps, a force
  file ``<out>_fd.dat`` (the drivers' reactions ``-sum V f`` [nN] per component, the largest
  damage) and, when ``ndump > 0``, dumps ``<out>_damage.<step>.dump`` (id x y z c_dmg).

Pre-cracks. LAMMPS cannot delete bonds, but ``pair peri`` builds its bond family once, from a
neighbour list that honours ``neigh_modify exclude``. The points that lose bonds to a crack get
atom types such that "the pair's types are excluded" is true exactly for the bonds the crack
removes (a greedy colouring, checked against pdnet's own rule); the deck excludes those type
pairs during a ``run 0``, then lifts the exclusion so that the contact force sees every pair.
Every kind of pdnet crack (segment or band, any number) is expressed this way, bond for bond.

This module writes files and runs nothing.
"""
from __future__ import annotations

import os
import re

import numpy as np

from .. import _convert as cv
from ..body import Body
from ..bonds import pair_list
from ..units import KERNEL_UNITS

__all__ = ["write_lammps_deck", "crack_types", "lammps_differences", "DeckError", "DATA_FILE", "DECK_FILE"]

DATA_FILE = "data.peri"
DECK_FILE = "in.pdnet"
#: lattice spacing written for a body without one, as a fraction of the horizon: small enough
#: that LAMMPS' volume factor and contact force act on no bond (see :func:`write_lammps_deck`)
TINY_LATTICE = 1e-9

assert KERNEL_UNITS.length == 1e-6 and KERNEL_UNITS.time == 1e-6, "kernel units are LAMMPS micro"


class DeckError(ValueError):
    """A scene that cannot be written as a LAMMPS deck; the message says why."""


def crack_types(body: Body, x_kernel: np.ndarray, horizon_kernel: float):
    """Atom types whose excluded pairs are exactly the bonds that ``body.cracks`` remove.

    Returns ``(types, excluded, n_removed)``: ``types`` (N,) int64 >= 1 (1: points that lose no
    bond), ``excluded`` a sorted list of type pairs (a, b) with a <= b, ``n_removed`` the number of
    physical bonds removed. For every pair within the horizon (pdnet's bond test),
    ``(types[i], types[j])`` is excluded if and only if a crack cuts the bond i-j.
    """
    n = body.n
    if not body.cracks:
        return np.ones(n, dtype=np.int64), [], 0
    pairs = pair_list(x_kernel, horizon_kernel)
    cut = np.zeros(pairs.shape[0], dtype=bool)
    xi, xj = body.positions[pairs[:, 0]], body.positions[pairs[:, 1]]
    for crack in body.cracks:
        cut |= crack.cuts(xi, xj)
    n_removed = int(cut.sum())
    types = np.ones(n, dtype=np.int64)
    if n_removed == 0:
        return types, [], 0
    touched = np.unique(pairs[cut].ravel())
    is_t = np.zeros(n, dtype=bool)
    is_t[touched] = True
    # the pairs between two touched points, with their status (1: removed), from both ends
    keep = is_t[pairs[:, 0]] & is_t[pairs[:, 1]]
    p, s = pairs[keep], cut[keep].astype(np.int8)
    a = np.concatenate([p[:, 0], p[:, 1]])
    b = np.concatenate([p[:, 1], p[:, 0]])
    st = np.concatenate([s, s])
    order = np.argsort(a, kind="stable")
    a, b, st = a[order], b[order], st[order]
    start = np.searchsorted(a, touched)
    stop = np.searchsorted(a, touched, side="right")
    # Greedy colouring. status[k][l]: whether the pairs between colours k and l are removed (one
    # value for all of them); pend[i][l]: the status an uncoloured point i has with colour l
    # (all its coloured partners of colour l agree on it, as the choice below keeps them).
    colour = np.zeros(n, dtype=np.int64)          # 0: not coloured yet
    status: list[dict] = []
    pend: dict[int, dict] = {int(i): {} for i in touched}
    for t, i in enumerate(touched.tolist()):
        nb, sb = b[start[t]:stop[t]].tolist(), st[start[t]:stop[t]].tolist()
        need = pend.pop(i)
        free = [(j, v) for j, v in zip(nb, sb) if colour[j] == 0]
        chosen = 0
        for k in range(1, len(status) + 1):
            sk = status[k - 1]
            if all(sk.get(l, v) == v for l, v in need.items()) and \
                    all(pend[j].get(k, v) == v for j, v in free):
                chosen = k
                break
        if chosen == 0:
            status.append({})
            chosen = len(status)
        colour[i] = chosen
        for l, v in need.items():
            status[chosen - 1][l] = v
            status[l - 1][chosen] = v
        for j, v in free:
            pend[j][chosen] = v
    types[touched] = colour[touched] + 1
    excluded = sorted({(min(k, l) + 1, max(k, l) + 1) for k in range(1, len(status) + 1)
                       for l, v in status[k - 1].items() if v == 1})
    return types, excluded, n_removed


def lammps_differences(body: Body, *, compat: str, contact: bool, volume_correction: bool,
                       setup_bonds: bool) -> list[str]:
    """What an exported deck computes differently from pdnet run with these options (one line each).

    Empty for pdnet's LAMMPS mode on a body with a lattice constant.
    """
    notes = []
    lattice = body.lattice_constant is not None
    if lattice and not contact:
        notes.append("LAMMPS' contact force is always on (pdnet: off); identical while no pair comes "
                     "closer than min(0.9 |X_i - X_j|, 1.35 lc)")
    if lattice and not volume_correction:
        notes.append("LAMMPS always applies its volume factor to the bonds within lc/2 of the horizon "
                     "(pdnet: off)")
    if body.cracks and not setup_bonds:
        notes.append("the pre-cracks need a run 0, so the setup force has the bond term "
                     "(pdnet: setup_bonds = false); step 1 differs")
    return notes


def _ranges(ids: np.ndarray) -> list[str]:
    """Sorted LAMMPS ids as 'a:b' ranges."""
    ids = np.unique(ids)
    if ids.size == 0:
        return []
    breaks = np.flatnonzero(np.diff(ids) != 1)
    lo = np.concatenate([ids[:1], ids[breaks + 1]])
    hi = np.concatenate([ids[breaks], ids[-1:]])
    return [f"{a}" if a == b else f"{a}:{b}" for a, b in zip(lo.tolist(), hi.tolist())]


def _wrap(head: str, words: list[str], width: int = 100) -> str:
    lines, cur = [], head
    for w in words:
        if len(cur) + 1 + len(w) > width:
            lines.append(cur + " &")
            cur = "    " + w
        else:
            cur += " " + w
    lines.append(cur)
    return "\n".join(lines)


def _num(v: float) -> str:
    return f"{float(v):.17g}"


def write_lammps_deck(folder, body: Body, material, *, drivers, initial_velocity, dt: float, steps: int,
                      setup_bonds: bool = True, every: int = 100, fields_every: int = 0,
                      notes=(), source: str = "", overwrite: bool = False) -> dict:
    """Write ``folder/data.peri`` and ``folder/in.pdnet`` for the body, material and drivers.

    Parameters
    ----------
    body : Body (SI); its ``lattice_constant`` is LAMMPS' ``lattice`` spacing. A body without one
        gets ``TINY_LATTICE`` x the horizon: LAMMPS' volume factor then acts only on bonds within
        that distance of the horizon and its contact force only on pairs closer than 1.35 of it
        (the returned ``at_horizon`` counts the bonds concerned).
    material : PMB (c, horizon, s00, alpha, density; SI)
    drivers : [(group name, (vx, vy, vz) [m/s] with None for a free component)]
    initial_velocity : (N, 3) [m/s] or None; driven components take the driver's value
    dt : time step [s]; steps : number of steps
    setup_bonds : start with the bond force in the setup force (a ``run 0`` before the run, as
        pdnet's ``setup_bonds=True``); a body with pre-cracks always has the ``run 0``
    every : output interval of the force file; fields_every : dump interval (0: none)
    notes : lines for the deck's header (what is not exact)
    overwrite : replace existing files (default: refuse)

    Returns a dict: ``deck``, ``data`` (paths), ``types``, ``excluded`` (type pairs),
    ``removed`` (bonds removed by the cracks), ``at_horizon``, ``lattice`` [um], ``notes`` (the
    given ones and those of the lattice spacing).
    """
    folder = os.fspath(folder)
    deck_path, data_path = os.path.join(folder, DECK_FILE), os.path.join(folder, DATA_FILE)
    if os.path.exists(folder) and not os.path.isdir(folder):
        raise DeckError(f"{folder}: exists and is not a folder (give a folder for {DATA_FILE} and {DECK_FILE})")
    if not overwrite:
        for p in (deck_path, data_path):
            if os.path.exists(p):
                raise DeckError(f"{p} exists and is kept (pdnet export --overwrite, or overwrite=True, replaces it)")
    if int(steps) != steps or steps < 0:
        raise DeckError(f"steps must be a non-negative integer, got {steps!r}")
    n = body.n
    x = cv.length(body.positions)
    horizon = float(cv.length(material.horizon))
    if body.lattice_constant is not None:
        lc = float(cv.length(body.lattice_constant))
        at_horizon = 0
    else:
        lc = TINY_LATTICE * horizon
        r = pair_list(x, horizon + lc)
        d = np.linalg.norm(x[r[:, 0]] - x[r[:, 1]], axis=1)
        at_horizon = int(np.count_nonzero(np.abs(d - horizon) <= 0.5 * lc))
    notes = list(notes)
    if at_horizon:
        notes.append(f"{at_horizon} bonds lie within {TINY_LATTICE:g} horizon of the horizon and get "
                     f"LAMMPS' volume factor (the body has no lattice constant)")
    types, excluded, removed = crack_types(body, x, horizon)
    v = np.zeros((n, 3)) if initial_velocity is None else np.array(initial_velocity, dtype=float)
    if v.shape != (n, 3):
        raise DeckError(f"initial_velocity must have shape ({n}, 3), got {v.shape}")
    groups = []
    for name, vel in drivers:
        if not re.fullmatch(r"[A-Za-z0-9_]+", name):
            raise DeckError(f"driven group {name!r}: LAMMPS ids take letters, digits and underscores only")
        idx = body.group(name)
        if idx.size == 0:
            raise DeckError(f"driven group {name!r} is empty")
        for d_, vd in enumerate(vel):
            if vd is not None:
                v[idx, d_] = vd
        groups.append((name, idx, vel))
    vk = cv.velocity(v) + 0.0                 # no "-0" in the file
    vol = cv.volume(body.volumes)
    rho = np.broadcast_to(cv.density(material.density), (n,))
    pad = horizon + lc
    lo, hi = x.min(axis=0) - pad, x.max(axis=0) + pad
    os.makedirs(folder, exist_ok=True)

    with open(data_path, "w") as fh:
        fh.write(f"LAMMPS data file (atom_style peri, units micro) written by pdnet from {source or 'a body'}\n\n")
        fh.write(f"{n} atoms\n{int(types.max())} atom types\n\n")
        for k, ax in enumerate("xyz"):
            fh.write(f"{_num(lo[k])} {_num(hi[k])} {ax}lo {ax}hi\n")
        fh.write("\nAtoms # peri\n\n")
        for i in range(n):
            fh.write(f"{i + 1} {types[i]} {_num(vol[i])} {_num(rho[i])} {_num(x[i, 0])} {_num(x[i, 1])} "
                     f"{_num(x[i, 2])}\n")
        fh.write("\nVelocities\n\n")
        for i in range(n):
            fh.write(f"{i + 1} {_num(vk[i, 0])} {_num(vk[i, 1])} {_num(vk[i, 2])}\n")

    c = float(cv.micromodulus(material.c))
    skin = lc if body.lattice_constant is not None else 0.1 * horizon
    L = []
    L.append(f"# LAMMPS deck written by pdnet from {source or 'a body'}: pdnet's LAMMPS mode (compat = \"lammps\")")
    L.append(f"# {n} points, {len(groups)} driven groups, {removed} bonds removed by pre-cracks.")
    L.append("# Run it in this folder:  mpirun -np 4 lmp -in in.pdnet   (or lmp -in in.pdnet)")
    L.append("# Options: -var nsteps N  -var nout N (force file interval)  -var ndump N (dumps, 0: none)  -var out PREFIX")
    L.append("# Units micro: pg, um, us; force 1 nN; the per-atom force is a force density (see docs/lammps.md).")
    for note in notes:
        L.append(f"# NOT EXACT: {note}")
    L += ["", f"variable out    index out", f"variable nsteps index {int(steps)}", f"variable nout   index {int(every) or 1}",
          f"variable ndump  index {int(fields_every)}", "",
          "units           micro", "dimension       3", "boundary        m m m", "atom_style      peri",
          "atom_modify     map array", f"neighbor        {_num(skin)} bin", "neigh_modify    every 1 delay 0 check yes",
          f"read_data       {DATA_FILE}", "",
          "# only the lattice spacing is used: the volume factor near the horizon and the contact distance",
          f"lattice         sc {_num(lc)}", "pair_style      peri/pmb",
          f"pair_coeff      * * {_num(c)} {_num(horizon)} {_num(material.s00)} {_num(material.alpha)}", ""]
    if excluded:
        L.append(f"# pre-cracks: the {removed} removed bonds are exactly the pairs of these atom types while")
        L.append("# the bond family is built (run 0); the exclusion is lifted afterwards for the contact force")
        for a, b in excluded:
            L.append(f"neigh_modify    exclude type {a} {b}")
    if excluded or setup_bonds:
        L.append("run             0 post no")
    if excluded:
        L.append("neigh_modify    exclude none")
    L.append("")
    L.append("fix             nve all nve")
    L.append("fix             sf all store/force")
    L.append("compute         vf all property/atom vfrac")
    for d_, ax in enumerate("xyz"):
        L.append(f"variable        r{ax} atom -c_vf*f_sf[{d_ + 1}]")
    cols = []
    for name, idx, vel in groups:
        g = f"g_{name}"
        L.append(_wrap(f"group           {g} id", _ranges(idx + 1)))
        comps = " ".join("NULL" if vd is None else "0.0" for vd in vel)
        L.append(f"fix             set_{name} {g} setforce {comps}")
        L.append(f"compute         r_{name} {g} reduce sum v_rx v_ry v_rz")
        cols += [f"c_r_{name}[{k}]" for k in (1, 2, 3)]
    L += ["compute         dmg all damage/atom", "compute         dmax all reduce max c_dmg", "",
          f"timestep        {_num(cv.time(dt))}", "thermo          ${nout}",
          "thermo_style    custom step time ke c_dmax " + " ".join(cols),
          "thermo_modify   norm no format float %.10g",
          _wrap("fix             fd all ave/time ${nout} 1 ${nout}", cols + ["c_dmax", "file", "${out}_fd.dat",
                                                                          "format", "\" %.17g\""]),
          'if "${ndump} > 0" then &',
          '  "dump dd all custom ${ndump} ${out}_damage.*.dump id x y z c_dmg" &',
          '  "dump_modify dd format float %.17g sort id"',
          "run             ${nsteps}", ""]
    with open(deck_path, "w") as fh:
        fh.write("\n".join(L))
    return {"deck": deck_path, "data": data_path, "types": int(types.max()), "excluded": excluded,
            "removed": removed, "at_horizon": at_horizon, "lattice": lc, "notes": notes}
