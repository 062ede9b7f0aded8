"""Checkpoint and restart: a run killed by a real signal resumes bit for bit."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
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


@pytest.mark.slow
def test_killed_run_resumes_bitwise(tmp_path):
    steps = 4000
    scene = tmp_path / "s.toml"
    scene.write_text(SCENE % steps)
    # the uninterrupted reference
    ref = tmp_path / "ref.h5"
    p = _cli(str(scene), "-o", str(ref), "--quiet")
    assert p.wait(timeout=300) == 0, p.stderr.read()
    # the same run, killed part-way with SIGKILL
    run = tmp_path / "run.h5"
    p = _cli(str(scene), "-o", str(run), "--quiet")
    try:
        deadline = time.time() + 200
        written = 0
        while time.time() < deadline:
            time.sleep(0.2)
            try:
                state, _ = last_checkpoint(run)
                written = pdnet.read_run(run)["series"]["step"].size
            except (ValueError, OSError, KeyError, RuntimeError):     # (a file being written)
                continue
            if state["step"] >= 200:
                break
        assert p.poll() is None, "the run ended before it could be killed: make it longer"
    finally:
        p.send_signal(signal.SIGKILL)
        p.wait()
    before = pdnet.read_run(run)
    assert before["attrs"]["status"] == "running"
    n_before = before["series"]["step"].size
    assert n_before >= written > 0
    assert before["series"]["step"][-1] < steps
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
