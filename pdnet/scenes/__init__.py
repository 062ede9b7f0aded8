"""Scene builders: functions that return a :class:`pdnet.Body`, and fibre-resolved mats.

The mats (:func:`fibre_mat`, :func:`single_fibre` and their types, from :mod:`pdnet.scenes.mats`)
are loaded on first use (their derivations import scipy.optimize).
"""
import importlib

from .basic import block, plate, fibre, add_strips, linear_profile

__all__ = ["block", "plate", "fibre", "add_strips", "linear_profile"]
from .networks import NetworkInfo, random_network, aligned_network, centre_crack, PAPER_NETWORK

__all__ += ["NetworkInfo", "random_network", "aligned_network", "centre_crack", "PAPER_NETWORK"]

_LAZY = {
    "fibre_mat": ("pdnet.scenes.mats", "fibre_mat"),
    "single_fibre": ("pdnet.scenes.mats", "single_fibre"),
    "FibreProperties": ("pdnet.scenes.mats", "FibreProperties"),
    "FibreLattice": ("pdnet.scenes.mats", "FibreLattice"),
    "FibreMat": ("pdnet.scenes.mats", "FibreMat"),
    "MatInfo": ("pdnet.scenes.mats", "MatInfo"),
    "affine_modulus": ("pdnet.scenes.mats", "affine_modulus"),
    "ARRANGEMENTS": ("pdnet.scenes.mats", "ARRANGEMENTS"),
}
__all__ += sorted(_LAZY)


def __getattr__(name):
    try:
        mod, attr = _LAZY[name]
    except KeyError:
        raise AttributeError(f"module 'pdnet.scenes' has no attribute {name!r}") from None
    value = getattr(importlib.import_module(mod), attr)
    globals()[name] = value
    return value
