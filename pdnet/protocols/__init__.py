"""Protocols: what drives runs to an end (a tensile test to failure of a fibre-resolved mat or fibre;
a run file continued from its last checkpoint)."""
from .mat_test import FibreBreak, MatTest, break_quasi_static, pull_mat
from .resume import resume

__all__ = ["FibreBreak", "MatTest", "break_quasi_static", "pull_mat", "resume"]
