"""Quasi-static solvers: adaptive dynamic relaxation (:mod:`.adr`) and the implicit, event-driven
fracture solver of bond networks (:mod:`.implicit`)."""
from .adr import QuasiStaticResult, fictitious_density, quasi_static, relax
from .implicit import BondNetwork, FractureRun, fracture

__all__ = ["QuasiStaticResult", "fictitious_density", "quasi_static", "relax", "BondNetwork", "FractureRun",
           "fracture"]
