"""What the machine can hold: memory estimates checked before large arrays are built."""
from __future__ import annotations

import os
import warnings

from .errors import UserError

__all__ = ["available_memory", "check_memory", "format_bytes"]


def available_memory() -> int:
    """Bytes of memory available to a new allocation (``MemAvailable``; total memory elsewhere)."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return 1 << 62


def format_bytes(n: float) -> str:
    for unit, size in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n:.0f} B"


def check_memory(nbytes: float, what: str) -> None:
    """Raise :class:`UserError` when ``what`` needs more than the available memory; warn (with the
    estimate) above half of it. Called before the arrays are built."""
    avail = available_memory()
    if nbytes > avail:
        raise UserError(f"{what} needs about {format_bytes(nbytes)}, more than the {format_bytes(avail)} "
                        "of memory available on this machine")
    if nbytes > 0.5 * avail:
        warnings.warn(f"{what} needs about {format_bytes(nbytes)} of the {format_bytes(avail)} of memory "
                      "available", RuntimeWarning, stacklevel=3)
