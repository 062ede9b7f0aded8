"""Ensembles on a real Dask LocalCluster of 2 workers, on a tiny scene."""
from __future__ import annotations

import csv
import json
import math
import os

import numpy as np
import pytest
from scipy import stats

pytest.importorskip("distributed")

import pdnet
from pdnet.ensembles import parse_seeds, parse_vary

SCENE = """
[body]
kind = "plate"
width = "40 um"
height = "40 um"
thickness = "5 um"
spacing = "5 um"
[material]
c = "174.5664 pg/(us^2 um^5)"
horizon = "15 um"
s00 = 0.00296
density = "1250 kg/m^3"
[loading]
axis = "y"
strip = "10 um"
speed = "2 um/us"
[solver]
steps = 300
[output]
every = 10
"""


def test_parsers():
    assert parse_seeds("0:4") == [0, 1, 2, 3]
    assert parse_seeds("3,7") == [3, 7]
    assert parse_vary(["material.horizon=15 um,20 um"]) == {"material.horizon": ["15 um", "20 um"]}
    with pytest.raises(ValueError, match="table.key"):
        parse_vary(["horizon=1"])
    with pytest.raises(ValueError, match="--seeds"):
        parse_seeds("a:b")


@pytest.mark.slow
def test_ensemble_on_local_cluster(tmp_path):
    scene = tmp_path / "s.toml"
    scene.write_text(SCENE)
    out = tmp_path / "ens"
    vary = {"material.s00": [0.00296, 0.004, -1.0]}    # -1 is invalid: that task must fail alone
    res = pdnet.ensemble(scene, [0, 1, 2], vary, out_dir=str(out), n_workers=2)
    assert len(res.rows) == 9
    failed = res.failed()
    assert len(failed) == 3 and all("s00 must be > 0" in r["error"] for r in failed)
    done = [r for r in res.rows if r["status"] == "complete"]
    assert all(os.path.exists(r["run_file"]) for r in done)
    assert all(pdnet.read_run(r["run_file"])["attrs"]["status"] == "complete" for r in done)
    # physics: a larger critical stretch carries a larger peak force
    f = {s: np.mean([r["peak_force"] for r in done if r["material.s00"] == s]) for s in (0.00296, 0.004)}
    assert f[0.004] > 1.2 * f[0.00296]
    # aggregation: recompute mean, std and the t-interval from the task rows
    for s in res.summary:
        vals = np.array([r[s["quantity"]] for r in done if r["material.s00"] == s["material.s00"]])
        assert s["n"] == vals.size == 3
        assert s["mean"] == pytest.approx(vals.mean())
        half = stats.t.ppf(0.975, 2) * vals.std(ddof=1) / math.sqrt(3)
        assert s["ci95_high"] - s["mean"] == pytest.approx(half, abs=1e-12 * abs(s["mean"]) + 1e-300)
    rows = list(csv.DictReader(open(out / "tasks.csv")))
    assert len(rows) == 9 and {r["status"] for r in rows} == {"complete", "failed"}
    assert json.load(open(out / "summary.json"))["summary"]
    assert (out / "distributions.png").stat().st_size > 0
    # running again skips the complete tasks and retries the failed ones
    again = pdnet.ensemble(scene, [0, 1, 2], vary, out_dir=str(out), n_workers=2)
    assert sum(bool(r.get("skipped")) for r in again.rows) == 6
    assert len(again.failed()) == 3
    assert [r.get("peak_force") for r in again.rows] == [r.get("peak_force") for r in res.rows]


@pytest.mark.slow
def test_ensemble_on_a_running_scheduler_by_address(tmp_path):
    """--scheduler ADDRESS: tasks go to an already running Dask scheduler (here a LocalCluster's)."""
    from dask.distributed import LocalCluster
    import logging
    scene = tmp_path / "s.toml"
    scene.write_text(SCENE)
    with LocalCluster(n_workers=1, threads_per_worker=1, dashboard_address=None,
                      silence_logs=logging.ERROR) as cluster:
        res = pdnet.ensemble(scene, [0, 1], None, out_dir=str(tmp_path / "e"), scheduler=cluster.scheduler_address)
    assert [r["status"] for r in res.rows] == ["complete", "complete"]
    assert res.rows[0]["peak_force"] == res.rows[1]["peak_force"] > 0   # a deterministic scene: seeds agree
