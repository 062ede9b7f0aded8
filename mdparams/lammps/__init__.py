"""Readers for LAMMPS output: logs (thermo blocks) and text dumps (frames, streamed)."""

from .dump import Box, Frame, iter_dump, read_dump, dump_summary
from .log import DeformFix, LammpsLog, ThermoRun, read_log

__all__ = ["Box", "Frame", "iter_dump", "read_dump", "dump_summary", "DeformFix", "LammpsLog", "ThermoRun", "read_log"]
