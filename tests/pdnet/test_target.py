"""pdnet/_target.py: 512-bit vectors asked of Numba only on AVX-512 hosts, never over the user's choice.

Reference: the host's own feature list (llvmlite) and the two documented ways out
(``NUMBA_CPU_FEATURES`` set by the user, ``PDNET_VECTOR_WIDTH=256``).
"""
from __future__ import annotations

import os
import subprocess
import sys

import llvmlite.binding as ll

CODE = ("import pdnet.kernels, numba.core.config as c; from pdnet import _target; "
        "print(_target.WIDE_VECTORS, c.CPU_FEATURES)")


def _run(**env):
    e = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CPU_FEATURES", "PDNET_VECTOR_WIDTH")}
    e.update(env)
    out = subprocess.run([sys.executable, "-c", CODE], env=e, capture_output=True, text=True, check=True)
    wide, features = out.stdout.split(maxsplit=1)
    return wide == "True", features.strip()


def test_wide_vectors_follow_the_host():
    has_avx512 = bool(ll.get_host_cpu_features().get("avx512f", False))
    wide, features = _run()
    assert wide == has_avx512
    if wide:
        assert features.endswith(",-prefer-256-bit") and "+avx512f" in features
    else:
        assert features == "None"


def test_the_users_choice_wins():
    assert _run(PDNET_VECTOR_WIDTH="256") == (False, "None")
    mine = ll.get_host_cpu_features().flatten()
    assert _run(NUMBA_CPU_FEATURES=mine) == (False, mine)
