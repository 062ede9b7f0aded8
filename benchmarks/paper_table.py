"""The paper's Table 2 (E, strength, K_IC, K_IIC, theta_0) from the four network cases.

    .venv/bin/python benchmarks/paper_table.py --out results/paper_table          # paper size
    .venv/bin/python benchmarks/paper_table.py --fibres 30 --out /tmp/pt          # reduced, minutes

See pdnet/paper/table.py for the options and docs/networks.md for measured figures.
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from pdnet.paper.table import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
