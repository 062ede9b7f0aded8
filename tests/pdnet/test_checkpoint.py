"""Checkpoint and restart: a run killed by a real signal resumes bit for bit."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import pdnet
from pdnet.io.hdf5 import last_checkpoint
from pdnet.protocols import resume

REPO = Path(__file__).resolve().parents[2]

SCENE = """
[body]
kind = "plate"
width = "60 um"
height = "60 um"
thickness = "5 um"
spacing = "5 um"
[material]
c = "174.5664 pg/(us^2 um^5)"
horizon = "15 um"
s00 = 0.00296
density = "1250 kg/m^3"
[[crack]]
p0 = ["15 um", "30 um"]
p1 = ["45 um", "30 um"]
[loading]
axis = "y"
strip = "10 um"
speed = "2 um/us"
[solver]
compat = "lammps"
setup_bonds = true
dt = "2e-3 us"
steps = %d
[output]
every = 10
fields_every = 50
fields = ["displacement", "damage"]
checkpoint_every = 20
"""


def _cli(*args, **kw):
    env = dict(os.environ, PYTHONPATH=str(REPO))
    return subprocess.Popen([sys.executable, "-m", "pdnet.cli", "run", *args], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


# The killed run: the command line's own main, with the time series observer wrapped to send
# the process a real SIGKILL right after it has written the row of step KILL_AT (a row past the
# last checkpoint, so resume must drop or redo what came after it). A kill at a chosen step, not
# at a moment the test guesses: the run cannot end before it, however fast the machine.
KILLED = """
import os, signal, sys
from pdnet import observers
from pdnet.cli import main
write = observers.TimeSeries.observe
def observe(self, sim, run):
    write(self, sim, run)
    if sim.step == %d:
        os.kill(os.getpid(), signal.SIGKILL)
observers.TimeSeries.observe = observe
sys.exit(main(sys.argv[1:]))
"""


@pytest.mark.slow
def test_killed_run_resumes_bitwise(tmp_path):
    steps, kill_at, checkpoint_every = 4000, 1010, 20          # rows every 10 steps (SCENE)
    scene = tmp_path / "s.toml"
    scene.write_text(SCENE % steps)
    # the uninterrupted reference
    ref = tmp_path / "ref.h5"
    p = _cli(str(scene), "-o", str(ref), "--quiet")
    assert p.wait(timeout=300) == 0, p.stderr.read()
    # the same run, killed part-way with SIGKILL
    run = tmp_path / "run.h5"
    env = dict(os.environ, PYTHONPATH=str(REPO))
    p = subprocess.run([sys.executable, "-c", KILLED % kill_at, "run", str(scene), "-o", str(run), "--quiet"],
                       env=env, capture_output=True, text=True, timeout=300)
    assert p.returncode == -signal.SIGKILL, (p.returncode, p.stderr)
    before = pdnet.read_run(run)
    assert before["attrs"]["status"] == "running"
    n_before = before["series"]["step"].size
    assert before["series"]["step"][-1] == kill_at
    state, _ = last_checkpoint(run)
    assert state["step"] == kill_at - kill_at % checkpoint_every < kill_at
    # resume from the command line
    p = _cli("--resume", str(run), "--quiet")
    assert p.wait(timeout=300) == 0, p.stderr.read()
    a = pdnet.read_run(ref)
    b = pdnet.read_run(run)
    assert b["attrs"]["status"] == "complete"
    for k in a["series"]:
        np.testing.assert_array_equal(a["series"][k], b["series"][k], err_msg=k)
    for k in a["fields"]:
        np.testing.assert_array_equal(a["fields"][k], b["fields"][k], err_msg=k)
    sa, _ = last_checkpoint(ref)
    sb, _ = last_checkpoint(run)
    for k in sa:
        np.testing.assert_array_equal(sa[k], sb[k], err_msg=k)
    assert sb["step"] == steps
    assert a["series"]["broken_bonds"][-1] > 0
    # nothing written before the kill was lost or changed
    for k in before["series"]:
        np.testing.assert_array_equal(before["series"][k], b["series"][k][:n_before], err_msg=k)


def test_resume_in_python_and_refusals(tmp_path):
    scene = tmp_path / "s.toml"
    scene.write_text(SCENE % 100)
    sc = pdnet.load_scene(scene)
    sim, _ = sc.run(output=str(tmp_path / "r.h5"), progress=False)
    with pytest.raises(ValueError, match="already complete"):
        resume(tmp_path / "r.h5")
    sc.output.pop("checkpoint_every")
    sc.run(output=str(tmp_path / "n.h5"), progress=False)
    with pytest.raises(ValueError, match="has no checkpoints"):
        resume(tmp_path / "n.h5")
