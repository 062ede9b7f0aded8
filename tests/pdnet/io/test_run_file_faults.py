"""Run-file faults: nothing a user had is lost, a corrupted file is never continued, a full disk is
one line. The table of these cases is the section "Run files" of docs/reliability.md."""
from __future__ import annotations

import fcntl
import os
import signal
import subprocess
import sys
from contextlib import contextmanager
from pathlib import Path

import h5py
import numpy as np
import pytest

import pdnet
from pdnet import cli, observers
from pdnet.errors import UserError
from pdnet.io import hdf5
from pdnet.protocols import resume

REPO = Path(__file__).resolve().parents[3]

# a 100-point line fibre: fast
FIBRE = """
[body]
kind = "fibre"
length = "500 um"
spacing = "5 um"
[material]
c = "0.6819 pg/(us^2 um^5)"
horizon = "15 um"
s00 = 0.00148
density = "1250 kg/m^3"
[loading]
axis = "x"
strip = "50 um"
speed = "1 um/us"
[solver]
dt = "1e-4 us"
steps = %(steps)s
[output]
every = 100
fields_every = %(fe)d
checkpoint_every = %(cp)d
"""


def _scene(tmp_path, name="s.toml", steps=2000, cp=500, fe=500):
    p = tmp_path / name
    p.write_text(FIBRE % {"steps": steps, "cp": cp, "fe": fe})
    return p


def _main(capsys, *args):
    status = cli.main([str(a) for a in args])
    return status, capsys.readouterr().err


def _one_line(err: str, *words, prefix="pdnet: error:"):
    lines = [ln for ln in err.strip().splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith(prefix), err
    for w in words:
        assert w in lines[0], (w, lines[0])
    return lines[0]


def _signal_at(monkeypatch, step, sig=signal.SIGINT):
    """Send ``sig`` to this process when the time series records ``step`` (a real signal at a
    chosen step, not after a guessed wall time)."""
    write = observers.TimeSeries.observe

    def observe(self, sim, run):
        write(self, sim, run)
        if sim.step == step:
            os.kill(os.getpid(), sig)

    monkeypatch.setattr(observers.TimeSeries, "observe", observe)


# --------------------------------------------------------------------------- --overwrite never loses the old run
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_stopped_overwrite_keeps_the_old_run_and_resumes_into_it(tmp_path, capsys, monkeypatch, sig):
    scene = _scene(tmp_path)
    out = tmp_path / "r.h5"
    assert _main(capsys, "run", scene, "-o", out, "--quiet")[0] == 0
    old = out.read_bytes()
    old_side = (tmp_path / "r.xdmf").read_text()
    _signal_at(monkeypatch, 1200, sig)
    status, err = _main(capsys, "run", scene, "-o", out, "--quiet", "--overwrite")
    monkeypatch.undo()
    assert status == 130
    part = tmp_path / "r.h5.part"
    _one_line(err, f"the new run is in {part}", f"--resume {part}", "(from step 1200)",
              f"{out}, the earlier run, is intact")
    assert out.read_bytes() == old and (tmp_path / "r.xdmf").read_text() == old_side
    a = pdnet.read_run(part)["attrs"]
    assert a["status"] == "interrupted" and a["replaces"] == "r.h5"
    assert f"stopped by {sig.name} at step 1200" in a["message"]
    # the interrupted run continues from its checkpoint and then replaces the old file
    assert _main(capsys, "run", "--resume", part, "--quiet")[0] == 0
    assert not part.exists() and not (tmp_path / "r.h5.part.lock").exists()
    run = pdnet.read_run(out)
    assert run["attrs"]["status"] == "complete" and "replaces" not in run["attrs"]
    assert run["series"]["step"][-1] == 2000 and run["fields"]["step"].tolist() == [0, 500, 1000, 1500, 2000]
    # the resumed run equals an uninterrupted one bit for bit
    assert _main(capsys, "run", scene, "-o", tmp_path / "again.h5", "--quiet")[0] == 0
    again = pdnet.read_run(tmp_path / "again.h5")
    for k in ("step", "reaction", "kinetic_energy"):
        np.testing.assert_array_equal(run["series"][k], again["series"][k])
    np.testing.assert_array_equal(run["fields"]["displacement"], again["fields"]["displacement"])


def test_overwrite_stopped_by_an_error_keeps_the_old_run(tmp_path, monkeypatch):
    scene = pdnet.load_scene(_scene(tmp_path))
    out = tmp_path / "r.h5"
    scene.run(output=str(out), progress=False)
    old = out.read_bytes()
    write = observers.TimeSeries.observe

    def observe(self, sim, run):
        write(self, sim, run)
        if sim.step == 700:
            raise RuntimeError("a bug in an observer")

    monkeypatch.setattr(observers.TimeSeries, "observe", observe)
    with pytest.raises(RuntimeError):
        pdnet.load_scene(_scene(tmp_path)).run(output=str(out), progress=False, overwrite=True)
    assert out.read_bytes() == old
    assert pdnet.read_run(tmp_path / "r.h5.part")["attrs"]["status"] == "interrupted"
    assert not (tmp_path / "r.h5.lock").exists()


def test_interrupted_replacement_is_not_replaced_by_the_next_overwrite(tmp_path, capsys, monkeypatch):
    scene = _scene(tmp_path)
    out = tmp_path / "r.h5"
    assert _main(capsys, "run", scene, "-o", out, "--quiet")[0] == 0
    _signal_at(monkeypatch, 1200)
    assert _main(capsys, "run", scene, "-o", out, "--quiet", "--overwrite")[0] == 130
    monkeypatch.undo()
    part = (tmp_path / "r.h5.part").read_bytes()
    status, err = _main(capsys, "run", scene, "-o", out, "--quiet", "--overwrite")
    assert status == 2
    _one_line(err, "r.h5.part: holds a run that was to replace r.h5", "--resume")
    assert (tmp_path / "r.h5.part").read_bytes() == part


def test_ctrl_c_during_set_up_says_no_run_file_was_written(tmp_path, capsys, monkeypatch):
    import pdnet.solver as solver

    def stopped(self, *a, **k):
        raise KeyboardInterrupt
    monkeypatch.setattr(solver.Simulation, "_keyword_observers", stopped)
    out = tmp_path / "r.h5"
    status, err = _main(capsys, "run", _scene(tmp_path), "-o", out, "--quiet")
    assert status == 130
    _one_line(err, "interrupted during set-up; no run file was written")
    assert not out.exists() and not (tmp_path / "r.h5.lock").exists()
    out.write_text("an earlier run")
    status, err = _main(capsys, "run", _scene(tmp_path), "-o", out, "--quiet", "--overwrite")
    _one_line(err, "interrupted during set-up; nothing was written", "the earlier run, is intact")
    assert out.read_text() == "an earlier run" and not (tmp_path / "r.h5.part").exists()


def test_ctrl_c_while_the_file_is_created_leaves_nothing(tmp_path, monkeypatch):
    """A stop in the writer's set-up (while /static is written) removes the file and its lock."""
    scene = pdnet.load_scene(_scene(tmp_path))
    sim = scene.simulation()

    def stop(*a, **k):
        raise KeyboardInterrupt
    monkeypatch.setattr(hdf5.RunFile, "_write_static", stop)
    with pytest.raises(KeyboardInterrupt):
        hdf5.RunWriter(str(tmp_path / "r.h5"), sim)
    assert sorted(os.listdir(tmp_path)) == ["s.toml"]


# --------------------------------------------------------------------------- no file replaced that we did not create
def test_sidecar_name_taken_by_another_file_is_refused(tmp_path, capsys):
    notes = tmp_path / "mine.xdmf"
    notes.write_text("notes")
    status, err = _main(capsys, "run", _scene(tmp_path), "-o", tmp_path / "mine.h5", "--quiet")
    assert status == 2
    _one_line(err, "mine.xdmf: exists and would be replaced by the XDMF sidecar of mine.h5", "--overwrite")
    assert notes.read_text() == "notes" and not (tmp_path / "mine.h5").exists()
    with pytest.raises(UserError, match=r"give overwrite=True to replace it"):       # Python names its keyword
        pdnet.load_scene(_scene(tmp_path)).run(output=str(tmp_path / "mine.h5"))
    assert _main(capsys, "run", _scene(tmp_path), "-o", tmp_path / "mine.h5", "--quiet", "--overwrite")[0] == 0
    assert notes.read_text().startswith("<?xml")


def test_scene_file_is_never_the_sidecar(tmp_path, capsys):
    scene = tmp_path / "weird.xdmf"
    scene.write_text(FIBRE % {"steps": 200, "cp": 0, "fe": 100})
    text = scene.read_text()
    for extra in ((), ("--overwrite",)):
        status, err = _main(capsys, "run", scene, "-o", tmp_path / "weird.h5", "--quiet", *extra)
        assert status == 2
        _one_line(err, "weird.xdmf: the XDMF sidecar of weird.h5 would replace this input")
        assert scene.read_text() == text and not (tmp_path / "weird.h5").exists()


# --------------------------------------------------------------------------- checksums and resume
def _interrupted_run(tmp_path):
    out = tmp_path / "r.h5"
    pdnet.load_scene(_scene(tmp_path, steps=1000, cp=500, fe=250)).run(output=str(out), progress=False)
    with h5py.File(out, "r+") as f:
        f.attrs["status"] = np.bytes_(b"interrupted")
    return out


def _flip(path, dataset, chunk=0, at=5):
    with h5py.File(path, "r") as f:
        ds = f[dataset]
        offset = ds.id.get_chunk_info(chunk).byte_offset
    with open(path, "r+b") as fh:
        fh.seek(offset + at)
        b = fh.read(1)
        fh.seek(offset + at)
        fh.write(bytes([b[0] ^ 0xFF]))


@pytest.mark.parametrize("dataset", ["static/positions", "fields/displacement", "static/groups/top",
                                     "series/reaction", "static/volumes"])
def test_resume_refuses_a_file_that_fails_its_checksums(tmp_path, capsys, dataset):
    out = _interrupted_run(tmp_path)
    _flip(out, dataset)
    with pytest.raises(UserError, match=f"dataset /{dataset} fails its checksum"):
        resume(out)
    status, err = _main(capsys, "run", "--resume", out, "--quiet")
    assert status == 2
    _one_line(err, str(out), f"/{dataset}")
    with h5py.File(out, "r") as f:                      # not continued, not marked complete
        assert f.attrs["status"] == b"interrupted"
    status, err = _main(capsys, "info", out)
    assert status == 2
    _one_line(err, str(out), "corrupted run file")


def test_a_flipped_group_index_is_caught(tmp_path):
    """static/groups/* carry a checksum: a changed index is refused, not read as another point."""
    out = _interrupted_run(tmp_path)
    with h5py.File(out, "r") as f:
        before = f["static/groups/top"][:]
    _flip(out, "static/groups/top", at=0)
    with pytest.raises(UserError, match="corrupted"):
        pdnet.read_run(out)
    assert before.size > 0


def test_resume_of_foreign_hdf5_files(tmp_path):
    plain = tmp_path / "plain.h5"
    with h5py.File(plain, "w") as f:
        f["x"] = np.arange(3)
    with pytest.raises(UserError, match="not a pdnet run file"):
        resume(plain)
    posing = tmp_path / "posing.h5"                       # claims the schema, has nothing else
    with h5py.File(posing, "w") as f:
        f.attrs["schema"] = np.bytes_(b"pdnet-run")
        f.attrs["status"] = np.bytes_(b"interrupted")
        f.create_group("checkpoint/A")
    with pytest.raises(UserError, match="not a complete pdnet run file"):
        resume(posing)
    # a protocol's file (no checkpoints, no run options) is a run file but cannot be continued
    out = tmp_path / "t.h5"
    from pdnet import scenes
    from pdnet.protocols import tensile_test
    tensile_test(scenes.plate(40e-6, 40e-6, 5e-6, 5e-6), pdnet.PMB(1.36e28, 15e-6, 0.00148, density=1250.0),
                 speed=5.0, strip=10e-6, t_end=1e-8, output=str(out))
    with pytest.raises(UserError, match="has no checkpoints"):
        resume(out)


def test_info_of_a_killed_writer_says_so(tmp_path, capsys):
    """A writer killed with SIGKILL leaves status 'running' and no wall time: `info` says why."""
    code = ("import pdnet, os, signal\n"
            "from pdnet import observers\n"
            "w = observers.TimeSeries.observe\n"
            "def obs(self, sim, run):\n"
            "    w(self, sim, run)\n"
            "    if sim.step == 300: os.kill(os.getpid(), signal.SIGKILL)\n"
            "observers.TimeSeries.observe = obs\n"
            f"pdnet.load_scene({str(_scene(tmp_path))!r}).run(output={str(tmp_path / 'k.h5')!r}, progress=False)\n")
    r = subprocess.run([sys.executable, "-c", code], env=dict(os.environ, PYTHONPATH=str(REPO)),
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == -signal.SIGKILL
    status = cli.main(["info", str(tmp_path / "k.h5")])
    text = capsys.readouterr().out
    assert status == 0
    assert "status running (no process holds its lock: its writer stopped without closing it" in text
    assert "wall time   not recorded (the writer did not close the file)" in text and "nan" not in text


def test_huge_step_count_leaves_no_file(tmp_path, capsys):
    out = tmp_path / "r.h5"
    status, err = _main(capsys, "run", _scene(tmp_path, steps="99999999999999999999999"), "-o", out, "--quiet")
    assert status == 2
    _one_line(err, "steps = 99999999999999999999999 is more than the 2**62 steps")
    assert sorted(os.listdir(tmp_path)) == ["s.toml"]
    with pytest.raises(ValueError, match="2\\*\\*62"):
        pdnet.load_scene(_scene(tmp_path, steps=10)).simulation().run(steps=2**62, output=str(out))
    assert not out.exists() and not (tmp_path / "r.h5.lock").exists()


# --------------------------------------------------------------------------- a full disk
@contextmanager
def _file_size_limit(kb):
    """``ulimit -f KB`` for this process (the soft limit; the hard one is kept, so it is lifted after)."""
    import resource
    soft, hard = resource.getrlimit(resource.RLIMIT_FSIZE)
    if hard != resource.RLIM_INFINITY and hard < kb * 1024:
        pytest.skip("the hard file size limit is below the test's")
    resource.setrlimit(resource.RLIMIT_FSIZE, (kb * 1024, hard))
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_FSIZE, (soft, hard))


def test_full_disk_is_one_line_and_leaves_nothing(tmp_path, capsys):
    scene = _scene(tmp_path, steps=5000, cp=1000, fe=100)
    out = tmp_path / "r.h5"
    with _file_size_limit(200):
        status, err = _main(capsys, "run", scene, "-o", out, "--quiet")
    assert status == 2
    _one_line(err, "r.h5: cannot write the run file: the file size limit (200 kB) would be exceeded",
              "the incomplete run file was removed")
    assert sorted(os.listdir(tmp_path)) == ["s.toml"]                      # no junk, no lock, no sidecar
    assert _main(capsys, "run", scene, "-o", out, "--quiet")[0] == 0        # the rerun is not blocked
    old = out.read_bytes()
    limit = len(old) // 2048                         # room for the static part, not for the whole run
    assert limit > 100
    with _file_size_limit(limit):
        status, err = _main(capsys, "run", scene, "-o", out, "--quiet", "--overwrite")
    assert status == 2
    _one_line(err, "the incomplete run file was removed (the earlier run file is intact)")
    assert out.read_bytes() == old and not (tmp_path / "r.h5.part").exists()


@pytest.mark.skipif(not hasattr(os, "memfd_create") or not hasattr(fcntl, "F_SEAL_GROW"),
                    reason="needs memfd_create and file seals (Linux)")
def test_hdf5_write_failure_is_closed_cleanly(tmp_path):
    """The device stops taking writes between the writer's room check and HDF5's write (another
    process filled it): HDF5's write fails, the writer closes the file anyway (its descriptor
    pointed at a file in memory) and removes it; one line, no traceback, no crash when Python exits.
    The full device is a sealed copy of the file in memory: it reads, but cannot grow."""
    scene = _scene(tmp_path, steps=3000, cp=1000, fe=100)
    code = ("import fcntl, os, sys\n"
            "from pdnet.io import hdf5\n"
            "hdf5._check_room = lambda path, nbytes: None\n"
            "append, n = hdf5.RunWriter.append_fields, [0]\n"
            "def fill(self, sim, damage=None):\n"
            "    n[0] += 1\n"
            "    if n[0] == 3:\n"
            "        self.f.flush()\n"
            "        full = os.memfd_create('full', os.MFD_ALLOW_SEALING)\n"
            "        os.write(full, open(self.location, 'rb').read())\n"
            "        fcntl.fcntl(full, fcntl.F_ADD_SEALS, fcntl.F_SEAL_GROW | fcntl.F_SEAL_SHRINK)\n"
            "        os.dup2(full, self.f.id.get_vfd_handle())\n"
            "    return append(self, sim, damage)\n"
            "hdf5.RunWriter.append_fields = fill\n"
            "from pdnet import cli\n"
            f"sys.argv = ['pdnet', 'run', {str(scene)!r}, '-o', 'r.h5', '--quiet']\n"
            "cli.console()\n")
    r = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=dict(os.environ, PYTHONPATH=str(REPO)),
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 2, r.stderr
    _one_line(r.stderr, "r.h5: cannot write the run file: write failed", "was removed")
    assert sorted(os.listdir(tmp_path)) == ["s.toml"]


# --------------------------------------------------------------------------- pdnet export: one word for replacing
def test_export_replaces_with_overwrite_and_refuses_a_file_as_folder(tmp_path, capsys):
    scene = _scene(tmp_path, steps=100, cp=0, fe=0)
    out = tmp_path / "deck"
    assert _main(capsys, "export", scene, "-o", out)[0] == 0
    status, err = _main(capsys, "export", scene, "-o", out)
    assert status == 2
    _one_line(err, "exists", "--overwrite")
    assert _main(capsys, "export", scene, "-o", out, "--overwrite")[0] == 0
    assert _main(capsys, "export", scene, "-o", out, "--force")[0] == 0        # the old name still works
    assert "--force" not in cli._parser()._subparsers._group_actions[0].choices["export"].format_help()
    taken = tmp_path / "a_file"
    taken.write_text("mine")
    status, err = _main(capsys, "export", scene, "-o", taken)
    assert status == 2
    line = _one_line(err, str(taken), "not a folder")
    assert "Errno" not in line and taken.read_text() == "mine"


def test_mdparams_plots_into_a_file_is_one_line(tmp_path):
    from mdparams.errors import MDParamsError
    from mdparams.plots import write_plots
    taken = tmp_path / "plots"
    taken.write_text("mine")
    with pytest.raises(MDParamsError, match="plots: exists and is not a folder"):
        write_plots(None, taken)
    assert taken.read_text() == "mine"
