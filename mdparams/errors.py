"""The one exception type that mdparams raises for bad input or an impossible analysis."""

from __future__ import annotations

from os import PathLike

__all__ = ["MDParamsError"]


class MDParamsError(ValueError):
    """Bad input, or a quantity that cannot be derived honestly from the input.

    The message names the file and, where known, the line (1-based), so the CLI can print it
    as one line.

    Parameters
    ----------
    message : str
        What is wrong, in words.
    path : str or PathLike, optional
        The file concerned.
    line : int, optional
        1-based line number in ``path``.
    """

    def __init__(self, message: str, path: str | PathLike | None = None, line: int | None = None):
        self.path = None if path is None else str(path)
        self.line = line
        self.reason = message
        where = ""
        if self.path is not None:
            where = self.path + (f", line {line}" if line is not None else "") + ": "
        super().__init__(where + message)
