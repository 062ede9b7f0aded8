"""``pdnet export``: a scene as a LAMMPS deck, run by LAMMPS under MPI, against pdnet's LAMMPS mode.

Reference: LAMMPS 22 Jul 2025 from PyPI (pair peri/pmb), run with ``mpirun -np 2`` on the exported
files. Pass criteria as in tests/test_lammps_crosscheck.py: positions to 1e-9 of the largest
displacement, the damage of every point equal at every dump, the drivers' forces to 1e-6 of their
peak, and LAMMPS' bond count equal to pdnet's.
"""
from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import pdnet
from pdnet import _convert as cv
from pdnet import scenes
from pdnet.bonds import pair_list
from pdnet.cli import main as cli_main
from pdnet.io.lammps_deck import crack_types
from pdnet.scene import load_scene

from .lammps_ref import damage_dumps, read_fd

# 200 x 200 um single layer, delta = 3 dx, a pre-crack 2a = 80 um inclined at 30 deg to x (a
# segment crack: the geometric rule, which LAMMPS gets as excluded type pairs); the crack runs
SCENE = """
[body]
kind = "plate"
width = "200 um"
height = "200 um"
thickness = "5 um"
spacing = "5 um"

[material]
c = "174.5664 pg/(us^2 um^5)"
horizon = "15 um"
s00 = 0.00296
alpha = 0.25
density = "1250 kg/m^3"

[[crack]]
kind = "segment"
p0 = ["65.35898 um", "80 um"]
p1 = ["134.64102 um", "120 um"]

[loading]
axis = "y"
strip = "25 um"
speed = "1 um/us"

[solver]
compat = "lammps"
setup_bonds = true
dt = "1e-3 us"
steps = 400

[output]
every = 10
fields_every = 10
"""


def test_crack_types_exclude_exactly_the_cut_bonds():
    # two cracks in a 3D block: an inclined segment crack and a band crack
    body = scenes.block((200e-6, 200e-6, 30e-6), 5e-6)
    body.cracks.append(scenes.centre_crack((200e-6, 200e-6, 30e-6), 80e-6, 45.0))
    body.cracks.append(pdnet.BandCrack((100e-6, 40e-6), 30e-6))
    x, h = cv.length(body.positions), float(cv.length(15e-6))
    types, excluded, removed = crack_types(body, x, h)
    pairs = pair_list(x, h)
    cut = np.zeros(pairs.shape[0], dtype=bool)
    for c in body.cracks:
        cut |= c.cuts(body.positions[pairs[:, 0]], body.positions[pairs[:, 1]])
    ti, tj = types[pairs[:, 0]], types[pairs[:, 1]]
    ex = set(excluded)
    by_type = np.array([(min(a, b), max(a, b)) in ex for a, b in zip(ti.tolist(), tj.tolist())])
    assert removed == cut.sum() > 1000
    np.testing.assert_array_equal(by_type, cut)
    assert types.max() < 20                      # a handful of types, not one per point


def test_export_refuses_to_overwrite(tmp_path, capsys):
    scene = tmp_path / "plate.toml"
    scene.write_text(SCENE)
    out = tmp_path / "deck"
    assert cli_main(["export", str(scene), "-o", str(out)]) == 0
    deck = (out / "in.pdnet").read_text()
    assert cli_main(["export", str(scene), "-o", str(out)]) == 2
    assert "exists" in capsys.readouterr().err
    assert (out / "in.pdnet").read_text() == deck


def _mpi_lammps():
    bindir = Path(sys.executable).parent
    lmp, mpirun = bindir / "lmp", bindir / "mpirun"
    if not (lmp.exists() and mpirun.exists()):
        msg = "LAMMPS (lmp) and mpirun not installed: pip install lammps mpich"
        if os.environ.get("CI"):
            pytest.fail(msg)
        pytest.skip(msg)
    env = dict(os.environ)
    lib = str(Path(sys.prefix) / "lib")
    env["LD_LIBRARY_PATH"] = lib + (":" + env["LD_LIBRARY_PATH"] if env.get("LD_LIBRARY_PATH") else "")
    env["OMP_NUM_THREADS"] = "1"
    return lmp, mpirun, env


def _export_and_run(tmp_path, text):
    """Export the scene ``text``, run it with mpirun -np 2: (pdnet Simulation, log, dump frames, fd)."""
    lmp, mpirun, env = _mpi_lammps()
    scene_path = tmp_path / "scene.toml"
    scene_path.write_text(text)
    deck = tmp_path / "deck"
    assert cli_main(["export", str(scene_path), "-o", str(deck)]) == 0
    proc = subprocess.run([str(mpirun), "-np", "2", str(lmp), "-in", "in.pdnet", "-log", "log.lammps",
                           "-screen", "none"], cwd=deck, env=env, capture_output=True, text=True, timeout=600)
    log = (deck / "log.lammps").read_text() if (deck / "log.lammps").exists() else ""
    assert proc.returncode == 0, f"LAMMPS failed: {proc.stderr[-2000:]}\n{log[-3000:]}"
    assert "on 2 procs" in log
    sim = load_scene(scene_path).simulation()
    assert int(re.search(r"total # of bonds = (\d+)", log).group(1)) == sim.bonds.n_directed
    return sim, log, damage_dumps(deck / "out"), read_fd(deck / "out_fd.dat")


def _compare(sim, frames, names, fd, damage_atol=0.0):
    """Advance sim through the dump steps: (position error / max displacement, force error / peak).

    The damage of every point is asserted equal (to ``damage_atol``: with unequal volumes the sums
    of the partners' volumes are added in another order, a difference of 1e-16).
    """
    col = {n: k for k, n in enumerate(names)}
    rows = {int(r[0]): r for r in fd}
    x0 = sim.body.positions / 1e-6
    peak = np.abs(fd[:, col["c_r_top[2]"]]).max()
    pos_err = max_u = force_err = 0.0
    for step, cols in frames.items():
        if step > sim.step:
            sim.run(steps=step - sim.step, every=step - sim.step)
        np.testing.assert_array_equal(cols["id"], np.arange(1, sim.body.n + 1))
        xl = np.column_stack([cols["x"], cols["y"], cols["z"]])
        max_u = max(max_u, np.abs(xl - x0).max())
        pos_err = max(pos_err, np.abs(sim.positions / 1e-6 - xl).max())
        if step > 0:
            np.testing.assert_allclose(sim.damage(), cols["c_dmg"], rtol=0, atol=damage_atol,
                                       err_msg=f"damage differs at step {step}")
            react = sim.reactions() / 1e-9          # nN, per driven group (bottom, top)
            for g, name in enumerate(("bottom", "top")):
                for d, ax in enumerate("123"):
                    force_err = max(force_err, abs(react[g, d] - rows[step][col[f"c_r_{name}[{ax}]"]]) / peak)
    return pos_err / max_u, force_err


@pytest.mark.lammps
def test_exported_plate_under_mpi_matches_lammps_mode(tmp_path):
    sim, log, frames, (names, fd) = _export_and_run(tmp_path, SCENE)
    assert "400 steps with 1600 atoms" in log
    assert sim.compat == "lammps" and sim.setup_bonds
    assert sorted(frames) == list(range(0, 401, 10))
    pos_err, force_err = _compare(sim, frames, names, fd)
    print(f"exported plate, 2 MPI ranks: position error {pos_err:.3g}, force error {force_err:.3g}")
    assert sim.broken_bonds() > 200 and frames[400]["c_dmg"].max() > 0.5   # the crack ran
    assert pos_err < 1e-9
    assert force_err < 1e-6


NETWORK = """
[body]
kind = "random_network"
size = ["200 um", "200 um", "5 um"]
spacing = "5 um"
fibres_per_pair = 6
seed = 3

[material]
c = "0.6819 pg/(us^2 um^5)"
horizon = "30 um"
s00 = 0.00148
density = "1250 kg/m^3"

[loading]
strip = "25 um"
speed = "1 um/us"

[solver]
dt = "5e-3 us"
steps = 60

[output]
every = 5
fields_every = 5
"""


@pytest.mark.lammps
def test_exported_network_matches_native_mode(tmp_path):
    # a fibre network has no lattice constant: pdnet's native mode (no contact, no volume
    # factor), which the deck reproduces with a vanishing lattice spacing
    sim, log, frames, (names, fd) = _export_and_run(tmp_path, NETWORK)
    assert sim.compat == "native" and not sim.contact and not sim.volume_correction
    pos_err, force_err = _compare(sim, frames, names, fd, damage_atol=1e-12)
    print(f"exported network, 2 MPI ranks: position error {pos_err:.3g}, force error {force_err:.3g}")
    assert sim.broken_bonds() > 100                  # the mat fails in this window
    assert pos_err < 1e-9
    assert force_err < 1e-6
