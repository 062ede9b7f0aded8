"""The time step's effect on the table's quantities (a reduced network, so it takes minutes).

    .venv/bin/python benchmarks/paper_table_dt.py [fibres]      # default 30 fibres per face pair

Runs the random untreated network (intact and mode-I) at dt = 0.8, 0.5, 0.25 and 0.1 x the
Silling-Askari bound and prints E, the peak stresses and K_IC; the paper's dt (1e-12 s) is about
1e4 times below the bound of these networks.
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from pdnet.paper.table import run_case, CRACK_LENGTH, SIZE  # noqa: E402
from pdnet.analysis import k_i_centre_crack  # noqa: E402


def main(fibres=30):
    print(f"random untreated, {fibres} fibres per face pair (cross-section scaled by 150/{fibres})")
    print("| dt / bound | dt [s] | steps (intact) | E [MPa] | strength [MPa] | mode-I peak [MPa] | K_IC [MPa m^0.5] | wall [s] |")
    print("|---|---|---|---|---|---|---|---|")
    for safety in (0.8, 0.5, 0.25, 0.1):
        it, _ = run_case("random", "untreated", "intact", fibres=fibres, safety=safety, log=lambda s: None)
        m1, _ = run_case("random", "untreated", "mode1", fibres=fibres, safety=safety, log=lambda s: None)
        k = k_i_centre_crack(m1["peak_stress"], 0.5 * CRACK_LENGTH, 0.5 * SIZE[0])
        print(f"| {safety} | {it['dt']:.3g} | {it['steps']} | {it['E'] / 1e6:.0f} | {it['peak_stress'] / 1e6:.3f} | "
              f"{m1['peak_stress'] / 1e6:.3f} | {k / 1e6:.4f} | {it['wall_time'] + m1['wall_time']:.0f} |", flush=True)


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:]))
