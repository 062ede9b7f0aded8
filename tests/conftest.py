"""Shared fixtures: where shared/ lives, and the LAMMPS executable installed from PyPI."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared"


def shared_path(*parts) -> Path:
    """A path under ../shared; skips the test (fails in CI) when shared/ is absent."""
    p = SHARED.joinpath(*parts)
    if not p.exists():
        msg = f"{p} not found (shared/ must sit beside the repository)"
        if os.environ.get("CI"):
            pytest.fail(msg)
        pytest.skip(msg)
    return p


def _lammps():
    exe = Path(sys.executable).with_name("lmp")
    if not exe.exists():
        found = shutil.which("lmp")
        exe = Path(found) if found else None
    if exe is None:
        return None, None
    env = dict(os.environ)
    lib = str(Path(sys.prefix) / "lib")
    env["LD_LIBRARY_PATH"] = lib + (":" + env["LD_LIBRARY_PATH"] if env.get("LD_LIBRARY_PATH") else "")
    env["OMP_NUM_THREADS"] = "1"
    return exe, env


@pytest.fixture(scope="session")
def lammps():
    """A function running a LAMMPS deck: lammps(deck, workdir, **vars) -> workdir/out prefix.

    LAMMPS comes from PyPI (``pip install lammps mpich``); CI installs it, so
    there a missing LAMMPS fails instead of skipping.
    """
    exe, env = _lammps()
    if exe is None:
        if os.environ.get("CI"):
            pytest.fail("LAMMPS (lmp) not installed: pip install lammps mpich")
        pytest.skip("LAMMPS (lmp) not installed: pip install lammps mpich")

    def run(deck, workdir, **variables):
        workdir = Path(workdir)
        workdir.mkdir(parents=True, exist_ok=True)
        out = workdir / "out"
        cmd = [str(exe), "-in", str(deck), "-log", str(workdir / "log.lammps"), "-screen", "none",
               "-var", "out", str(out)]
        for k, v in variables.items():
            cmd += ["-var", k, str(v)]
        proc = subprocess.run(cmd, env=env, cwd=workdir, capture_output=True, text=True, timeout=600)
        if proc.returncode != 0:
            log = (workdir / "log.lammps").read_text()[-3000:] if (workdir / "log.lammps").exists() else ""
            raise RuntimeError(f"LAMMPS failed ({proc.returncode}): {proc.stderr[-2000:]}\n{log}")
        return out

    return run
