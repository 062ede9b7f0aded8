"""`pdnet paper`: stages as files, reuse, --from, the report; the MD path with LJ scales."""
from __future__ import annotations

import json
import subprocess
import sys
from html.parser import HTMLParser
from pathlib import Path

import pytest

from pdnet.io.hdf5 import read_run
from pdnet.paper.pipeline import Pipeline, PipelineError

from tests.conftest import shared_path

REPO = Path(__file__).resolve().parents[3]


class _Checker(HTMLParser):
    """Tag balance of an HTML page (void elements excepted) and its images' sources."""

    VOID = {"meta", "img", "br", "hr", "link", "input"}

    def __init__(self):
        super().__init__()
        self.stack, self.errors, self.images, self.parents = [], [], [], []

    def handle_starttag(self, tag, attrs):
        if tag == "li":
            self.parents.append(self.stack[-1] if self.stack else None)
        if tag == "img":
            self.images.append(dict(attrs)["src"])
        if tag not in self.VOID:
            self.stack.append(tag)

    def handle_endtag(self, tag):
        if not self.stack or self.stack[-1] != tag:
            self.errors.append(f"</{tag}> closes {self.stack[-1] if self.stack else 'nothing'}")
        else:
            self.stack.pop()


def _check_html(text, n_images):
    assert text.startswith("<!DOCTYPE html>")
    c = _Checker()
    c.feed(text)
    c.close()
    assert not c.errors and not c.stack, (c.errors, c.stack)
    assert all(p == "ul" for p in c.parents)                   # every <li> inside a <ul>
    assert len(c.images) == n_images and all(s.startswith("data:image/png;base64,") for s in c.images)
    assert "`" not in text                                     # Markdown code marks rendered, not printed


def test_html_of_markdown_is_balanced(tmp_path):
    from pdnet.paper.report import to_html
    (tmp_path / "a.png").write_bytes(b"\x89PNG\r\n\x1a\n")
    md = "# T\n\n- one `x`\n- **two**\n\n| a | b |\n|---|---|\n| 1 < 2 | `c` |\n\n![cap](a.png)\n\ntext *e*\n"
    _check_html(to_html(md, tmp_path), n_images=1)
    c = _Checker()
    c.feed("<ul><li>x</ul></li>")
    assert c.errors                                            # the checker itself can fail


@pytest.mark.slow
def test_pipeline_end_to_end_with_reuse(tmp_path):
    import numba
    numba.set_num_threads(1)        # tiny scenes: one thread is faster
    try:
        pipe = Pipeline(tmp_path / "rep", fibres=3, model="paper", log=lambda s: None)
        times = pipe.run()
        assert all(not t["reused"] for t in times.values())
        again = Pipeline(tmp_path / "rep", fibres=3, model="paper", log=lambda s: None).run()
        assert all(t["reused"] for t in again.values())
        part = Pipeline(tmp_path / "rep", fibres=3, model="paper", log=lambda s: None).run(from_stage="report")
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
        assert {"case", "model", "E", "strength", "K_IC", "K_IIC", "theta0"} <= set(row)
        assert row["model"] == "paper" and row["E"] > 0 and row["strength"] > 0
        # a toughness is a number or withheld with its reason, never both
        for k in ("K_IC", "K_IIC"):
            assert (row[k] is None) == (k in row["withheld"])
        for run in row["runs"].values():
            assert run["model"] == "paper" and run["dt"] > 0 and run["seed"] == 1
            assert read_run(rep / "runs" / run["run_file"])["attrs"]["status"] == "complete"
            assert (rep / "runs" / run["run_file"]).with_suffix(".xdmf").exists()
    assert res["mts_theta0"] == pytest.approx(-43.2, abs=0.05)       # signed, Erdogan-Sih at beta = 60
    md = (rep / "summary.md").read_text()
    assert "| aligned pristine | paper |" in md and "Time per stage" in md and "counter-clockwise" in md
    _check_html((rep / "summary.html").read_text(), n_images=len(res["figures"]))
    with pytest.raises(PipelineError, match="--from must be one of"):
        Pipeline(rep, fibres=3, model="paper").run(from_stage="nonsense")


@pytest.mark.slow
def test_md_path_needs_lj_scales_and_reports_the_calibration(tmp_path):
    md = {"pristine": str(shared_path("md", "kg_pristine")), "doped": str(shared_path("md", "kg_doped"))}
    with pytest.raises(PipelineError, match="LJ units; give --lj-scales"):
        Pipeline(tmp_path / "a", md=md, md_types=[1], model="paper", log=lambda s: None).run(until="parameters")
    import numba
    numba.set_num_threads(1)
    try:
        logged = []
        pipe = Pipeline(tmp_path / "b", md=md, md_types=[1], lj_scales=(0.5e-9, 4.0e-21, 1.66e-25),
                        model="paper", log=logged.append)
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
        said = [s for s in logged if s.startswith(f"  {m}: NOT CALIBRATED")]
        # on the console too; the target lies above every strength the grid allows, so no advice to widen
        assert len(said) == 1 and "lies" not in said[0] and "widen" not in said[0] and "no horizon" in said[0]


def test_cli_paper_errors():
    out = subprocess.run([sys.executable, "-m", "pdnet.cli", "paper", "--md-pristine", "/nonexistent"],
                         capture_output=True, text=True, env={"PYTHONPATH": str(REPO), "PATH": "/usr/bin:/bin"})
    assert out.returncode == 2 and "give both --md-pristine and --md-doped" in out.stderr


def test_report_folder_of_other_inputs_is_kept_unless_overwrite(tmp_path):
    rep = tmp_path / "rep"
    Pipeline(rep, log=lambda s: None).run(until="parameters")
    first = (rep / "stages" / "parameters.json").read_text()
    assert Pipeline(rep, log=lambda s: None).run(until="parameters")["parameters"]["reused"]
    # other inputs (the other mat model's parameters): refused before any work, the earlier stage kept
    with pytest.raises(PipelineError, match=r"other inputs .*'parameters'.*give --overwrite"):
        Pipeline(rep, model="paper", log=lambda s: None).run(until="parameters")
    assert (rep / "stages" / "parameters.json").read_text() == first
    # --from asks for the recomputation; --overwrite allows it
    assert not Pipeline(rep, log=lambda s: None).run(from_stage="parameters", until="parameters")["parameters"]["reused"]
    assert not Pipeline(rep, model="paper", overwrite=True, log=lambda s: None).run(until="parameters")["parameters"]["reused"]


def test_report_folder_that_is_not_a_report_or_is_busy(tmp_path):
    import fcntl
    import os
    other = tmp_path / "mine"
    other.mkdir()
    (other / "summary.md").write_text("my notes")
    with pytest.raises(PipelineError, match="is not a pdnet paper report.*--overwrite"):
        Pipeline(other)
    assert (other / "summary.md").read_text() == "my notes" and not (other / "stages").exists()
    (tmp_path / "f").write_text("")
    with pytest.raises(PipelineError, match="is a file"):
        Pipeline(tmp_path / "f")
    rep = Pipeline(tmp_path / "rep", log=lambda s: None)
    fd = os.open(tmp_path / "rep" / "stages" / "lock", os.O_RDWR | os.O_CREAT)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        with pytest.raises(PipelineError, match="another pdnet paper is writing"):
            rep.run(until="parameters")
    finally:
        os.close(fd)
    rep.run(until="parameters")


def test_cli_paper_refuses_a_folder_that_is_not_a_report(tmp_path):
    (tmp_path / "notes.txt").write_text("x")
    out = subprocess.run([sys.executable, "-m", "pdnet.cli", "paper", "-o", str(tmp_path)],
                         capture_output=True, text=True, env={"PYTHONPATH": str(REPO), "PATH": "/usr/bin:/bin"})
    assert out.returncode == 2 and len(out.stderr.strip().splitlines()) == 1 and "--overwrite" in out.stderr
