"""mdparams refuses mismatched or broken inputs with one line naming the file (and line); it never
writes over an input. The table of these cases is docs/reliability.md."""
from __future__ import annotations

import re

import numpy as np
import pytest

from mdparams import MDParamsError, analyze_run, iter_dump, read_log
from mdparams.cli import main
from pdnet.errors import UserError


def _cli(capsys, *args):
    status = main([str(a) for a in args])
    return status, capsys.readouterr().err


def _one_line(err, *words):
    lines = [ln for ln in err.strip().splitlines() if ln.startswith("mdparams: error")]
    assert len(lines) == 1, err
    for w in words:
        assert w in lines[0], (w, lines[0])


def test_mdparams_error_is_a_user_error():
    assert issubclass(MDParamsError, UserError)


def test_log_and_dump_of_different_runs(md, capsys):
    status, err = _cli(capsys, "analyze", "--log", md / "real_class2_pe" / "log.lammps",
                       "--dump", md / "kg_pristine" / "dump.fibre.lammpstrj")
    assert status == 2
    _one_line(err, "dump.fibre.lammpstrj", "1800 atoms", "420", "not the same run")
    status, err = _cli(capsys, "analyze", "--log", md / "kg_pristine" / "log.lammps",
                       "--dump", md / "kg_doped" / "dump.fibre.lammpstrj")
    assert status == 2
    _one_line(err, "kg_doped", "1843 atoms", "1800", "not the same run")


def test_box_of_the_dump_differs_from_the_log(md, tmp_path):
    text = (md / "kg_pristine" / "dump.fibre.lammpstrj").read_text()
    # move every frame's z upper bound by 1 sigma: same atoms, not the box the log reports
    lines = text.split("\n")
    for i, ln in enumerate(lines):
        if ln.startswith("ITEM: BOX BOUNDS"):
            lo, hi = lines[i + 3].split()
            lines[i + 3] = f"{lo} {float(hi) + 1.0!r}"
    dump = tmp_path / "dump.lammpstrj"
    dump.write_text("\n".join(lines))
    with pytest.raises(MDParamsError, match="box length of the dump .* not of the same run"):
        analyze_run(md / "kg_pristine" / "log.lammps", dump, types=[1])


def test_nan_in_a_used_log_column_names_the_line(md, tmp_path):
    src = md / "kg_pristine" / "log.lammps"
    run = [r for r in read_log(src).runs if len(r) > 100][-1]
    line = int(run.row_lines[50])
    col = run.names.index("Pzz")
    lines = src.read_text().split("\n")
    words = lines[line - 1].split()
    words[col] = "nan"
    lines[line - 1] = " ".join(words)
    log = tmp_path / "log.lammps"
    log.write_text("\n".join(lines))
    with pytest.raises(MDParamsError, match=rf"log.lammps, line {line}: column 'Pzz' .* is nan"):
        analyze_run(log, md / "kg_pristine" / "dump.fibre.lammpstrj", types=[1])


def test_nan_coordinate_names_the_line(md, tmp_path):
    lines = (md / "kg_pristine" / "dump.fibre.lammpstrj").read_text().split("\n")
    atoms = [i for i, ln in enumerate(lines) if ln.startswith("ITEM: ATOMS")]
    k = atoms[3] + 1 + 7                       # the 8th atom of the 4th frame
    names = lines[atoms[3]].split()[2:]
    words = lines[k].split()
    coordinate = next(n for n in ("x", "xu", "xs", "xsu") if n in names)
    words[names.index(coordinate)] = "nan"
    lines[k] = " ".join(words)
    dump = tmp_path / "dump.lammpstrj"
    dump.write_text("\n".join(lines))
    with pytest.raises(MDParamsError, match=rf"dump.lammpstrj, line {k + 1}: atom coordinates .* not finite"):
        analyze_run(md / "kg_pristine" / "log.lammps", dump, types=[1])


def test_cut_gzip_dump_names_the_file(md, tmp_path):
    data = (md / "variant_dumps" / "dump.unwrapped.lammpstrj.gz").read_bytes()
    cut = tmp_path / "cut.lammpstrj.gz"
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(MDParamsError, match=r"cut\.lammpstrj\.gz: the gzip stream is cut off"):
        list(iter_dump(cut))
    with pytest.warns(UserWarning, match="cut.lammpstrj.gz"):
        frames = list(iter_dump(cut, on_truncated="warn"))
    assert 0 < len(frames) < len(list(iter_dump(md / "variant_dumps" / "dump.unwrapped.lammpstrj.gz")))
    bad = tmp_path / "bad.gz"
    bad.write_bytes(b"\x1f\x8b" + bytes(100))
    with pytest.raises(MDParamsError, match="bad.gz"):
        list(iter_dump(bad))


def test_json_never_over_an_input_and_kept_unless_overwrite(md, tmp_path, capsys):
    log = tmp_path / "log.lammps"
    log.write_bytes((md / "kg_pristine" / "log.lammps").read_bytes())
    dump = md / "kg_pristine" / "dump.fibre.lammpstrj"
    before = log.read_bytes()
    status, err = _cli(capsys, "analyze", "--log", log, "--dump", dump, "--json", log, "--overwrite")
    assert status == 2
    _one_line(err, "is an input")
    assert log.read_bytes() == before
    out = tmp_path / "out.json"
    out.write_text("previous")
    status, err = _cli(capsys, "analyze", "--log", log, "--dump", dump, "--json", out, "--types", "1")
    assert status == 2
    _one_line(err, "exists", "--overwrite")
    assert out.read_text() == "previous"
    assert _cli(capsys, "analyze", "--log", log, "--dump", dump, "--json", out, "--types", "1", "--overwrite")[0] == 0
    assert '"G0"' in out.read_text()


def test_separation_default_uses_the_gap_and_reports_both(md):
    a = analyze_run(md / "kg_pristine" / "log.lammps", md / "kg_pristine" / "dump.fibre.lammpstrj", types=[1])
    d = a.parameters.details
    assert d["separation_criterion"] == "gap"
    by = d["separation_by_criterion"]
    assert by["gap"] is not None and by["force"] is not None
    assert a.parameters.strain_separation.value == by["gap"]
    assert any("strains by criterion" in n for n in d["notes"])
    # the uncertainty is at least the dump frame spacing around the separation strain
    fs = np.sort(a.frame_strain)
    k = int(np.searchsorted(fs, by["gap"]))
    assert a.parameters.strain_separation.uncertainty >= fs[k] - fs[k - 1] > 0


def test_internal_error_is_one_line_with_debug(md, capsys, monkeypatch):
    import mdparams.pipeline

    def boom(*a, **k):
        raise RuntimeError("an internal fault")
    monkeypatch.setattr(mdparams.pipeline, "analyze_run", boom)
    args = ["analyze", "--log", md / "kg_pristine" / "log.lammps", "--dump", md / "kg_pristine" / "dump.fibre.lammpstrj"]
    status, err = _cli(capsys, *args)
    assert status == 1
    assert re.fullmatch(r"mdparams: internal error: RuntimeError: an internal fault \(run again with --debug "
                        r"for the traceback\)\n", err)
    with pytest.raises(RuntimeError):
        main(["--debug", *map(str, args)])
