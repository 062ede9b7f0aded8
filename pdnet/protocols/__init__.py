"""Protocols: what drives runs to an end (a tensile test to failure of a fibre-resolved mat or fibre)."""
from .mat_test import FibreBreak, MatTest, break_quasi_static, pull_mat

__all__ = ["FibreBreak", "MatTest", "break_quasi_static", "pull_mat"]
