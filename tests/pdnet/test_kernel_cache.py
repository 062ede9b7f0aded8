"""Numba's disk cache and the kernels' rooms: no kernel read stale after a room it inlines changed."""
from __future__ import annotations

import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pdnet
from pdnet import kernels

PACKAGE = Path(pdnet.__file__).resolve().parent


def test_every_file_with_kernels_is_hashed():
    """A file that defines a Numba kernel or intrinsic is in KERNEL_SOURCES, so a change to it clears
    every kernel file's cache (a file added without it would be read stale by those that inline it)."""
    with_kernels = {p.resolve() for p in PACKAGE.rglob("*.py")
                    if re.search(r"@(njit|intrinsic|numba\.njit)\b|\bintrinsic\(", p.read_text())}
    assert with_kernels, "no kernel files found"
    assert with_kernels <= {Path(p).resolve() for p in kernels.KERNEL_SOURCES}


def test_import_leaves_the_stamp_of_the_current_sources():
    """The package's own stamp, written at import, matches its sources: a second check removes nothing."""
    if not os.access(kernels.CACHE_STAMP.parent, os.W_OK):
        return          # a read-only install: nothing is stamped, nothing is edited
    before = sorted(kernels.kernel_cache_files())
    assert kernels.refresh_kernel_cache() is False
    assert sorted(kernels.kernel_cache_files()) == before


# a caller cached on disk that inlines a function of another file, as the step loop inlines the rows
_CALLEE = "from numba import njit\n\n\n@njit(inline='always')\ndef g(x):\n    return x + {n}\n"
_CALLER = "from numba import njit\nfrom .callee import g\n\n\n@njit(cache=True)\ndef f(x):\n    return g(x)\n"
_RUN = textwrap.dedent("""
    import sys
    from pathlib import Path
    root = Path(sys.argv[1])
    sys.path.insert(0, str(root))
    if sys.argv[2] == "refresh":
        from pdnet.kernels import refresh_kernel_cache
        refresh_kernel_cache([root / "kpkg" / "callee.py", root / "kpkg" / "caller.py"], root / "stamp")
    from kpkg.caller import f
    print(f(1))
    """)


def _run(root: Path, mode: str) -> int:
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    out = subprocess.run([sys.executable, "-c", _RUN, str(root), mode], capture_output=True, text=True, env=env,
                         check=True)
    return int(out.stdout.split()[-1])


def _package(tmp_path: Path) -> Path:
    """The two-file package: ``caller.f`` cached on disk, inlining ``callee.g`` (x + 1)."""
    pkg = tmp_path / "kpkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "caller.py").write_text(_CALLER)
    (pkg / "callee.py").write_text(_CALLEE.format(n=1))
    return pkg


def test_a_changed_room_is_compiled_again(tmp_path):
    """Change the inlined function's file only: with the refresh the cached caller is compiled again
    and gives the new result (Numba alone checks the caller's file and reads the old code: with the
    refresh of modification times this project had, the second run gave the old result)."""
    pkg = _package(tmp_path)
    assert _run(tmp_path, "refresh") == 2
    assert kernels.kernel_cache_files([pkg / "caller.py"]), "the caller was not cached"
    assert _run(tmp_path, "refresh") == 2                      # unchanged: read from the cache
    (pkg / "callee.py").write_text(_CALLEE.format(n=2))
    assert _run(tmp_path, "refresh") == 3


def test_no_stamp_kept_no_cache_removed(tmp_path):
    """Where the stamp cannot be written (here its folder is a file), no cache file is removed: else
    every import would remove them all and Numba would compile every kernel again each time."""
    pkg = _package(tmp_path)
    assert _run(tmp_path, "plain") == 2
    cached = sorted(kernels.kernel_cache_files([pkg / "caller.py"]))
    assert cached
    blocker = tmp_path / "cache"
    blocker.write_text("not a folder")
    assert kernels.refresh_kernel_cache([pkg / "callee.py", pkg / "caller.py"], blocker / "stamp") is False
    assert sorted(kernels.kernel_cache_files([pkg / "caller.py"])) == cached
