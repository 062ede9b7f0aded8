"""Dump reader speed: mdparams.lammps.iter_dump vs ase.io.read(format="lammps-dump-text").

Reads (1) the largest shipped dump (../shared/md) and (2) a ~100 MB dump generated here in a
temporary folder (the pristine frames repeated with shifted steps), and prints MB/s for both
readers. ASE builds an Atoms object per frame; ours keeps every column as arrays.

Usage::

    python benchmarks/md_reader_speed.py [--size-mb 100] [--skip-ase-large]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
SHARED = REPO.parent / "shared" / "md"


def _time(fn) -> float:
    t = time.perf_counter()
    fn()
    return time.perf_counter() - t


def _ours(path: Path) -> int:
    from mdparams.lammps.dump import iter_dump

    return sum(1 for _ in iter_dump(path))


def _ase(path: Path) -> int:
    import ase.io

    return sum(1 for _ in ase.io.iread(str(path), format="lammps-dump-text", index=":"))


def _generate(src: Path, target_mb: float, dst: Path) -> None:
    text = src.read_text()
    frames = text.split("ITEM: TIMESTEP\n")[1:]
    written = 0
    step = 0
    with open(dst, "w") as fh:
        while written < target_mb * 1e6:
            for f in frames:
                _, rest = f.split("\n", 1)
                chunk = f"ITEM: TIMESTEP\n{step}\n{rest}"
                fh.write(chunk)
                written += len(chunk)
                step += 1
                if written >= target_mb * 1e6:
                    break


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size-mb", type=float, default=100.0)
    ap.add_argument("--skip-ase-large", action="store_true", help="do not run ASE on the generated file")
    args = ap.parse_args()
    if not SHARED.is_dir():
        sys.exit(f"shipped data not found at {SHARED}")
    dumps = sorted(SHARED.rglob("dump*.lammpstrj"), key=lambda p: p.stat().st_size)
    largest = dumps[-1]
    for fn in (_ours, _ase):  # warm up: imports are not part of the reading speed
        fn(dumps[0])
    print(f"{'file':<46} {'MB':>7} {'reader':<8} {'frames':>6} {'s':>7} {'MB/s':>7}")

    def report(path: Path, label: str, with_ase: bool = True) -> None:
        mb = path.stat().st_size / 1e6
        for name, fn in (("mdparams", _ours), ("ase", _ase)):
            if name == "ase" and not with_ase:
                continue
            n = [0]
            dt = _time(lambda: n.__setitem__(0, fn(path)))
            print(f"{label:<46} {mb:7.1f} {name:<8} {n[0]:6d} {dt:7.2f} {mb / dt:7.1f}")

    report(largest, str(largest.relative_to(SHARED)))
    with tempfile.TemporaryDirectory() as tmp:
        big = Path(tmp) / "dump.big.lammpstrj"
        _generate(largest, args.size_mb, big)
        report(big, f"generated ({args.size_mb:g} MB target)", with_ase=not args.skip_ase_large)
        os.remove(big)


if __name__ == "__main__":
    main()
