"""LAMMPS log reader on the shipped real logs (expected values read off the files by eye or
quoted from the case READMEs)."""

import warnings

import numpy as np
import pytest

from mdparams import MDParamsError, read_log


def test_single_run_columns_units_atoms_and_halt_message(md):
    log = read_log(md / "kg_pristine" / "log.lammps")
    assert log.units == "lj"
    assert log.version.startswith("22 Jul 2025")
    (run,) = log.runs
    # README: thermo columns, 6001 rows steps 0..120000, 1800 atoms, norm yes (LJ default)
    assert run.names == "Step Time Temp PotEng KinEng TotEng Press Pxx Pyy Pzz Lx Ly Lz Volume v_strain v_fz".split()
    assert len(run) == 6001 and run.steps[0] == 0 and run.steps[-1] == 120000
    assert run.natoms == 1800 and run.norm is True
    # the 'fix halt' line inside the thermo block is kept as a message, not parsed as a row
    assert run.messages == [(6112, "Fix halt condition for fix-id stop met on step 120000 with value 1")]
    # the row after the message is read (step 120000, v_fz 0.47551897 in the file)
    assert run["v_fz"][-1] == pytest.approx(0.47551897)
    assert [f.axes for f in run.deform] == [("z",)]
    assert log.pair_cutoff() == 2.5


def test_extensive_energy_uses_atom_count(md):
    run = read_log(md / "kg_doped" / "log.lammps").runs[0]
    # first row PotEng per atom (file) x N = 1843 (README)
    assert run.natoms == 1843
    assert run.extensive("PotEng")[0] == pytest.approx(run["PotEng"][0] * 1843)


def test_multirun_layouts_norm_and_messages(md):
    log = read_log(md / "variant_multirun" / "log.lammps")
    assert [r.layout for r in log.runs] == ["one", "one", "one", "multi", "one"]
    assert [r.command.split()[0] for r in log.runs] == ["minimize", "run", "run", "run", "run"]
    # README: run 2 is 'thermo_modify norm no'; thermo_style resets to the LJ default
    assert [r.norm for r in log.runs] == [True, True, False, True, True]
    r1, r2, r3, r4 = log.runs[1:]
    # the last row of run 1 and the first of run 2 are the same state (step 2000): per-atom
    # 14.027806 x 1800 = 25250.05 extensive, as written in run 2
    assert r1.steps[-1] == r2.steps[0] == 2000
    assert r1.extensive("PotEng")[-1] == pytest.approx(r2.extensive("PotEng")[0], rel=1e-6)
    assert len(r2.messages) == 6 and r2.messages[0][1].startswith("PRINT step 3000")
    # multi block: values from the log text
    assert r3.steps.tolist() == [8000, 9000, 10000, 11000]
    assert r3["TotEng"][0] == 14.4758 and r3["E_vdwl"][0] == -5.1297 and r3["Volume"][-1] == 46550.5046
    assert r4.names == ["Step", "Lz", "Pzz", "PotEng", "TotEng", "CPU"]
    assert r4["Lz"][0] == pytest.approx(29.09407)
    # runs with different columns are kept apart
    assert [[r.index for r in s] for s in log.segments()] == [[0], [1], [2], [3], [4]]


def test_repeated_first_row_not_doubled_when_runs_continue(md):
    log = read_log(md / "real_class2_pe" / "log.lammps")
    assert log.units == "real" and [r.norm for r in log.runs] == [False] * 4
    segs = log.segments()
    assert [[r.index for r in s] for s in segs] == [[0], [1, 2], [3]]
    merged = log.merged(segs[1])
    steps = merged["Step"]
    assert len(steps) == len(log.runs[1]) + len(log.runs[2]) - 1
    assert np.all(np.diff(steps) > 0)


def test_yaml_thermo(md):
    log = read_log(md / "variant_yaml" / "log.lammps")
    a, b = log.runs
    assert a.layout == b.layout == "yaml"
    assert len(a) == 31 and a.names[-1] == "v_strain" and len(a.names) == 15
    assert a["Lz"][0] == 24.5064566979 and a["Step"][-1] == 6000
    assert len(b) == 9 and b.names[:3] == ["Step", "Temp", "KinEng"] and b["Volume"][-1] == 56400.139702815


def test_truncated_log_reads_complete_rows_with_warning(md):
    with pytest.warns(UserWarning, match="ends inside the thermo block"):
        log = read_log(md / "variant_truncated" / "log.lammps")
    (run,) = log.runs
    # README: the last (partial) line is step 8200; the last complete row is step 8100
    assert run.truncated and run.steps[-1] == 8100 and len(run) == 82
    with pytest.warns(UserWarning):
        cut = read_log(md / "variant_truncated" / "log.cut_by_hand.lammps")
    assert cut.runs[0].steps[-1] == 71880  # the row before the 40-byte fragment


def test_not_a_log(md):
    with pytest.raises(MDParamsError, match=r"README.txt, line 1: not a LAMMPS log"):
        read_log(md / "README.txt")


def test_missing_column_names_file_and_line(md, tmp_path):
    lines = (md / "kg_pristine" / "log.lammps").read_text().splitlines(keepends=True)[:200]
    row = next(i for i, ln in enumerate(lines) if ln.split()[:1] == ["100"])
    words = lines[row].split()
    lines[row] = "   ".join(words[:5] + words[6:]) + "\n"  # drop one value (TotEng)
    bad = tmp_path / "log.missing"
    bad.write_text("".join(lines))
    with pytest.raises(MDParamsError) as info:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            read_log(bad)
    assert info.value.line == row + 1
    assert f"log.missing, line {row + 1}: thermo row has 15 values" in str(info.value)


def test_log_without_units(md, tmp_path):
    text = (md / "kg_pristine" / "log.lammps").read_text()
    bad = tmp_path / "log.nounits"
    bad.write_text(text.replace("units           lj\n", ""))
    log = read_log(bad)
    assert log.units is None
    with pytest.raises(MDParamsError, match="log.nounits: no 'units' command"):
        log.unit_style()
