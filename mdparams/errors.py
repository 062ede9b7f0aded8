"""The one exception type that mdparams raises for bad input or an impossible analysis."""

from __future__ import annotations

from pdnet.errors import UserError

__all__ = ["MDParamsError"]


class MDParamsError(UserError):
    """Bad input, or a quantity that cannot be derived honestly from the input.

    The message names the file and, where known, the line (1-based), so the CLI can print it
    as one line. A :class:`pdnet.errors.UserError` (the command lines of both packages print
    it as one line and exit with status 2).

    Parameters
    ----------
    message : str
        What is wrong, in words.
    path : str or PathLike, optional
        The file concerned.
    line : int, optional
        1-based line number in ``path``.
    """
