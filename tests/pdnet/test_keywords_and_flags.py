"""Python errors name the Python keyword, the command line names its flag.

A library function that raises ``UserError("... give overwrite=True ...", flags={"overwrite=True":
"--overwrite"})`` reads as Python to a Python caller; :func:`pdnet.errors.run_cli` prints its
``cli_message``, where each keyword is the command's flag. The source scan below finds any other
message that names a flag from library code (the class of ``plate.h5: exists (give --overwrite
to replace it)`` raised from ``Simulation.run``).
"""
from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

from pdnet.errors import UserError, run_cli

ROOT = Path(__file__).resolve().parents[2]

#: code that parses a command line's own text (its messages quote the flag being parsed), or whose
#: message names the keyword and the flag both
ALLOWED = {
    ("pdnet/ensembles.py", "parse_seeds"), ("pdnet/ensembles.py", "parse_vary"),
    ("pdnet/units.py", "parse_lj_scales"),
    ("pdnet/paper/table.py", "main"),                   # pdnet paper-table's own option parser
    ("pdnet/io/lammps_deck.py", "write_lammps_deck"),          # "pdnet export --force, or overwrite=True"
    ("pdnet/io/hdf5.py", "last_checkpoint"),            # "checkpoint_every / --checkpoint-every"
    ("mdparams/lammps/dump.py", "_truncated"),          # "on_truncated='warn' (CLI: --allow-truncated)"
}
_FLAG = re.compile(r"(?<![\w-])--[a-z][a-z-]+")


def _raises_naming_flags(root=ROOT):
    """(file, function, line, text) of each ``raise X("... --flag ...")`` without ``flags=`` outside the CLIs."""
    found = []
    for pkg in ("pdnet", "mdparams"):
        for path in sorted((root / pkg).rglob("*.py")):
            rel = path.relative_to(root).as_posix()
            if rel.endswith("cli.py"):
                continue
            tree = ast.parse(path.read_text())
            for func in ast.walk(tree):
                if not isinstance(func, (ast.FunctionDef, ast.AsyncFunctionDef)):
                    continue
                for node in ast.walk(func):
                    if not (isinstance(node, ast.Raise) and isinstance(node.exc, ast.Call)):
                        continue
                    if any(k.arg == "flags" for k in node.exc.keywords):
                        continue
                    text = " ".join(c.value for c in ast.walk(node.exc)
                                    if isinstance(c, ast.Constant) and isinstance(c.value, str))
                    if _FLAG.search(text) and (rel, func.name) not in ALLOWED:
                        found.append((rel, func.name, node.lineno, text))
    return found


def test_library_errors_name_keywords_not_flags():
    assert _raises_naming_flags() == []


def test_the_scan_finds_a_flag_in_a_library_message(tmp_path):
    """The scan itself can fail: a function raising a flag-naming message is found, one with flags= is not."""
    (tmp_path / "pdnet").mkdir()
    (tmp_path / "pdnet" / "probe.py").write_text(
        'def f():\n    raise ValueError("x exists (give --overwrite to replace it)")\n'
        'def g():\n    raise UserError("x exists (give overwrite=True)", flags={"overwrite=True": "--overwrite"})\n')
    assert [(r, f) for r, f, _, _ in _raises_naming_flags(tmp_path)] == [("pdnet/probe.py", "f")]


def test_run_file_that_exists_python_keyword_cli_flag(tmp_path, capsys):
    from pdnet.io.hdf5 import check_output_path
    p = tmp_path / "plate.h5"
    p.write_bytes(b"")
    with pytest.raises(UserError) as e:
        check_output_path(str(p))
    assert "give overwrite=True to replace it" in str(e.value) and "--" not in str(e.value)
    with pytest.raises(UserError) as e:                 # as the command line calls it
        check_output_path(str(p), flag="--overwrite")
    assert "give --overwrite to replace it" in str(e.value)


def test_run_cli_prints_the_flags_of_a_keyword_message(capsys):
    def command():
        raise UserError("x.h5: exists (give overwrite=True to replace it)", flags={"overwrite=True": "--overwrite"})
    assert run_cli("pdnet", command) == 2
    err = capsys.readouterr().err
    assert err == "pdnet: error: x.h5: exists (give --overwrite to replace it)\n"


def test_mdparams_axis_python_keyword_cli_flag():
    from mdparams.fibre import fibre_axis
    with pytest.raises(UserError) as e:
        fibre_axis(None)
    assert "axis=" in str(e.value) and "--axis" not in str(e.value)
    assert "(--axis)" in e.value.cli_message
