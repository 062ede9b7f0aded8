"""The ``mdparams`` command line: tables with units, JSON, and one-line failures."""

import json

import pytest

from mdparams.cli import main


@pytest.mark.slow
def test_analyze_prints_table_and_writes_json(md, tmp_path, capsys):
    d = md / "kg_pristine"
    out = tmp_path / "p.json"
    rc = main(["analyze", "--log", str(d / "log.lammps"), "--dump", str(d / "dump.fibre.lammpstrj"),
               "--types", "1", "--json", str(out), "--plots", str(tmp_path / "figs")])
    text = capsys.readouterr().out
    assert rc == 0
    assert "Young's modulus E" in text and "epsilon/sigma^3" in text and "epsilon/sigma^2" in text
    data = json.loads(out.read_text())
    assert data["units"] == "lj" and data["G0"]["unit"] == "epsilon/sigma^2"
    assert sorted(p.name for p in (tmp_path / "figs").iterdir()) == ["energy_strain.png", "radius_strain.png", "stress_strain.png"]


def test_info_log_and_dump(md, capsys):
    assert main(["info", str(md / "variant_multirun" / "log.lammps")]) == 0
    text = capsys.readouterr().out
    assert "runs: 5" in text and "multi" in text and "energies extensive" in text
    assert main(["info", str(md / "variant_dumps" / "dump.unwrapped.lammpstrj.gz")]) == 0
    text = capsys.readouterr().out
    assert "frames: 11" in text and "(gzip)" in text and "xu yu zu" in text


@pytest.mark.parametrize(
    "args, expect",
    [
        (["analyze", "--log", "{md}/README.txt", "--dump", "x"], "README.txt, line 1: not a LAMMPS log"),
        (["analyze", "--log", "{md}/kg_pristine/log.lammps", "--dump", "{md}/variant_truncated/dump.cut_by_hand.lammpstrj"],
         "ends early"),
        (["analyze", "--log", "{md}/kg_pristine/log.lammps", "--dump", "/no/such/dump"], "No such file"),
        (["analyze", "--log", "{md}/kg_pristine/log.lammps", "--dump", "{md}/kg_pristine/dump.fibre.lammpstrj", "--types", "a"],
         "--types must be comma-separated integers"),
        (["info", "/no/such/file"], "No such file"),
    ],
)
def test_failures_are_one_line_and_nonzero(md, capsys, args, expect):
    rc = main([a.format(md=md) for a in args])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc != 0
    assert len(err) == 1 and err[0].startswith("mdparams: error: ") and expect in err[0]
    assert "Traceback" not in err[0]


def test_usage_error_is_one_line(capsys):
    with pytest.raises(SystemExit) as info:
        main(["analyze", "--log", "x"])
    err = capsys.readouterr().err.strip().splitlines()
    assert info.value.code == 2 and len(err) == 1 and "--dump" in err[0]
