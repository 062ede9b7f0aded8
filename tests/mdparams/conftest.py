"""Shared fixtures: the real LAMMPS outputs in ``<repo>/../shared/md`` (read-only)."""

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
MD = REPO.parent / "shared" / "md"


@pytest.fixture(scope="session")
def md() -> Path:
    """Folder of the shipped LAMMPS cases; tests using it are skipped when it is absent."""
    if not (MD / "README.txt").is_file():
        pytest.skip(f"shipped LAMMPS outputs not found at {MD} (expected <repo>/../shared/md)")
    return MD
