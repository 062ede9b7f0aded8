"""mdparams: elastic and fracture parameters of a nanofibre from a LAMMPS tensile run.

The public API is small:

* :func:`analyze` (log + dump -> :class:`FibreParameters`), :func:`analyze_run` (the same with
  every intermediate series, for plots and checks);
* :class:`FibreParameters` and :class:`Quantity` (value, unit, uncertainty), with JSON I/O;
* :class:`LJScales` to give SI values of sigma [m], epsilon [J] and mass [kg];
* :func:`read_log`, :func:`iter_dump`, :func:`read_dump` for LAMMPS files;
* :class:`MDParamsError`, raised for bad input with the file and line in its message.

Modules: ``mdparams.lammps`` (readers), ``mdparams.units``, ``mdparams.fibre`` (geometry,
force, stress, strain), ``mdparams.elastic`` (E, nu, K), ``mdparams.fracture`` (W, U, D,
initiation, separation, G0), ``mdparams.results``, ``mdparams.plots``, ``mdparams.cli``.
"""

from .errors import MDParamsError
from .lammps import iter_dump, read_dump, read_log
from .pipeline import Analysis, analyze, analyze_run
from .results import FibreParameters, Quantity
from .units import LJScales

__all__ = [
    "Analysis",
    "FibreParameters",
    "LJScales",
    "MDParamsError",
    "Quantity",
    "analyze",
    "analyze_run",
    "iter_dump",
    "read_dump",
    "read_log",
]
