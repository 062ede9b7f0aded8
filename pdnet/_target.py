"""The machine code Numba generates for pdnet's kernels: 512-bit vectors where the CPU has AVX-512.

LLVM's tuning for Intel server CPUs prefers 256-bit vectors even where 512-bit registers exist
(``prefer-256-bit``). The bond loops are bound by their gathers and packed arithmetic: with
512-bit vectors rows of ~400 bonds run 1.26x faster, rows of 28 bonds (delta = 3 dx) 0.93x, as
they leave a longer scalar remainder (``benchmarks/bond_table.py``, ``docs/engine.md``). So unless the
user chose the features (``NUMBA_CPU_FEATURES``) or opts out (``PDNET_VECTOR_WIDTH=256``),
pdnet asks Numba for the host's features without that preference. This is Numba's process-wide
setting: it applies to what Numba compiles after pdnet is imported, in this process (code it
compiled before keeps its width). Results change only by the order of the vectorised force
sums (round-off); they stay the same for any number of threads.
"""
from __future__ import annotations

import os

from numba.core import config


def _prefer_wide_vectors() -> bool:
    """Set Numba's CPU features to the host's, without prefer-256-bit, on an AVX-512 x86 CPU."""
    if config.CPU_FEATURES is not None or os.environ.get("PDNET_VECTOR_WIDTH", "") == "256":
        return False
    try:
        import llvmlite.binding as ll
        features = ll.get_host_cpu_features()
    except RuntimeError:            # no feature detection on this platform
        return False
    if not features.get("avx512f", False):
        return False
    config.CPU_FEATURES = features.flatten() + ",-prefer-256-bit"
    return True


WIDE_VECTORS = _prefer_wide_vectors()
