"""The user docs: generated pages are what their script writes; every page the README lists exists."""
from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def test_tradeoffs_page_is_generated_from_its_data_file():
    out = subprocess.run([sys.executable, str(REPO / "benchmarks" / "tradeoffs_doc.py"), "--check"],
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stderr


def test_readme_pages_and_figures_exist():
    pages = set(re.findall(r"`(docs/[\w/.-]+\.md)`", (REPO / "README.md").read_text()))
    assert {"docs/scenes.md", "docs/mdparams.md", "docs/pipeline.md", "docs/tradeoffs.md", "docs/ensembles.md",
            "docs/lammps.md"} <= pages
    for page in pages:
        text = (REPO / page).read_text()
        for fig in re.findall(r"\]\((figures/[^)]+)\)", text):
            assert (REPO / "docs" / fig).exists(), f"{page}: {fig} missing"
