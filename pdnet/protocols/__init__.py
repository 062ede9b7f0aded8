"""Protocols: what drives runs to an end (a tensile test to failure of a fibre-resolved mat or fibre)."""
from .mat_test import MatTest, pull_mat

__all__ = ["MatTest", "pull_mat"]
