"""`pdnet paper`: stages as files, reuse, --from, the report; the MD path with LJ scales."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from pdnet.paper.pipeline import Pipeline, PipelineError

from .conftest import shared_path

REPO = Path(__file__).resolve().parents[1]


def test_pipeline_end_to_end_with_reuse(tmp_path):
    import numba
    numba.set_num_threads(1)        # tiny scenes: one thread is faster
    try:
        pipe = Pipeline(tmp_path / "rep", fibres=3, log=lambda s: None)
        times = pipe.run()
        assert all(not t["reused"] for t in times.values())
        again = Pipeline(tmp_path / "rep", fibres=3, log=lambda s: None).run()
        assert all(t["reused"] for t in again.values())
        part = Pipeline(tmp_path / "rep", fibres=3, log=lambda s: None).run(from_stage="report")
        assert [s for s, t in part.items() if not t["reused"]] == ["report"]
    finally:
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    rep = tmp_path / "rep"
    res = json.loads((rep / "results.json").read_text())
    assert len(res["table"]) == 4 and len(res["runs"]) == 12
    assert all((rep / r).exists() for r in res["runs"])
    assert all((rep / f).stat().st_size > 0 for f in res["figures"])
    cal = res["calibration"]
    # Table 1 -> the paper's Table 2 constants at its horizon (s0 to the printed digits)
    assert cal["pristine"]["horizon"] == 60e-6 and round(cal["pristine"]["s00"], 5) == 0.00148
    assert round(cal["doped"]["s00"], 5) == 0.00175
    for row in res["table"]:
        assert row["E"] > 0 and row["strength"] > 0 and row["K_IC"] > 0
    md = (rep / "summary.md").read_text()
    assert "| aligned pristine |" in md and "Time per stage" in md
    assert "<table>" in (rep / "summary.html").read_text()
    with pytest.raises(PipelineError, match="--from must be one of"):
        Pipeline(rep, fibres=3).run(from_stage="nonsense")


def test_md_path_needs_lj_scales_and_reports_the_calibration(tmp_path):
    md = {"pristine": str(shared_path("md", "kg_pristine")), "doped": str(shared_path("md", "kg_doped"))}
    with pytest.raises(PipelineError, match="LJ units; give --lj-sigma"):
        Pipeline(tmp_path / "a", md=md, md_types=[1], log=lambda s: None).run(until="parameters")
    import numba
    numba.set_num_threads(1)
    try:
        pipe = Pipeline(tmp_path / "b", md=md, md_types=[1], lj_scales=(0.5e-9, 4.0e-21, 1.66e-25),
                        log=lambda s: None)
        pipe.run(until="calibration")
    finally:
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    par = pipe.load("parameters")["result"]
    cal = pipe.load("calibration")["result"]
    for m in ("pristine", "doped"):
        # sigma^3/epsilon = 1.25e-28 / 4e-21 m^3/J: E in Pa = E_lj * 3.2e7 (mdparams gives E ~ 31-36 eps/sigma^3)
        assert 0.5e9 < par[m]["E"] < 2e9
        assert par[m]["md_peak_stress"] > 1e7
        assert cal[m]["strain_scale"] > 10      # PD fails far earlier than MD, as the paper says
        # a line fibre on a 5 um grid cannot reach tens of MPa: reported, not invented
        assert not cal[m]["calibrated"] and any("NOT CALIBRATED" in n for n in cal[m]["notes"])


def test_cli_paper_errors():
    out = subprocess.run([sys.executable, "-m", "pdnet.cli", "paper", "--md-pristine", "/nonexistent"],
                         capture_output=True, text=True, env={"PYTHONPATH": str(REPO), "PATH": "/usr/bin:/bin"})
    assert out.returncode == 2 and "give both --md-pristine and --md-doped" in out.stderr
