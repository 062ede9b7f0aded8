"""The one exception type for bad input, the engine's blow-up error and warning, and the one place
that turns errors into a CLI exit.

:class:`UserError` is what the library raises when the input (a file, a key, a parameter)
cannot be used; its message names the file, line or key. ``mdparams.MDParamsError`` and
``pdnet.scene.SceneError`` derive from it. Both command lines run their commands through
:func:`run_cli`: a user error is one line on stderr and exit status 2; an unexpected internal
error is one line plus a pointer to ``--debug`` (exit status 1); ``--debug`` shows the traceback.
"""
from __future__ import annotations

import os
import sys
from os import PathLike

__all__ = ["UserError", "BlowUpError", "PDNetWarning", "run_cli"]


class UserError(ValueError):
    """Bad input: a file, key or parameter that cannot be used as given.

    Parameters
    ----------
    message : str
        What is wrong, in words.
    path : str or PathLike, optional
        The file concerned; the message is prefixed with it.
    line : int, optional
        1-based line number in ``path``.
    flags : dict, optional
        The message names Python keywords (``"overwrite=True"``); on the command line each is
        shown as its flag (``{"overwrite=True": "--overwrite"}``): :attr:`cli_message`, which
        :func:`run_cli` prints. Python errors name the Python keyword, the CLI names its flag.
    """

    def __init__(self, message: str, path: str | PathLike | None = None, line: int | None = None, *,
                 flags: dict | None = None):
        self.path = None if path is None else str(path)
        self.line = line
        self.reason = message
        self.flags = dict(flags or {})
        where = ""
        if self.path is not None:
            where = self.path + (f", line {line}" if line is not None else "") + ": "
        super().__init__(where + message)

    @property
    def cli_message(self) -> str:
        """The message as the command line words it: each keyword of ``flags`` replaced by its flag."""
        text = str(self)
        for keyword, flag in self.flags.items():
            text = text.replace(keyword, flag)
        return text


class PDNetWarning(UserWarning):
    """A warning from pdnet (e.g. a time step above the stability bound)."""


class BlowUpError(RuntimeError):
    """The run became unstable: non-finite or runaway values.

    Attributes: ``step``, ``time`` [s], ``point`` (the first bad point), ``path``
    (the run file, which keeps everything written before the blow-up).
    """

    def __init__(self, message, step, time, point, path=None):
        super().__init__(message)
        self.step = step
        self.time = time
        self.point = point
        self.path = path


def _oserror_line(exc: OSError) -> str:
    name = getattr(exc, "filename", None)
    what = exc.strerror or str(exc)
    return f"{name}: {what}" if name else what


def run_cli(prog: str, command, debug: bool = False) -> int:
    """Run ``command()`` (returns an exit status) as a command line does.

    User errors (:class:`UserError`, a missing or unwritable file) print
    ``<prog>: error: <message>`` (one such line per problem) and return 2; Ctrl-C returns 130; anything else prints one
    line and a pointer to ``--debug`` and returns 1. With ``debug`` every error is re-raised
    (the traceback is shown).
    """
    try:
        return command()
    except UserError as exc:
        if debug:
            raise
        for line in exc.cli_message.splitlines() or [""]:      # several problems (a scene): a line each
            print(f"{prog}: error: {line}", file=sys.stderr)
        return 2
    except BrokenPipeError:              # output piped into `head`: stop quietly
        try:
            sys.stdout = open(os.devnull, "w")
        except OSError:
            pass
        return 1
    except OSError as exc:
        if debug:
            raise
        print(f"{prog}: error: {_oserror_line(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        if debug:
            raise
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130
    except MemoryError as exc:
        if debug:
            raise
        print(f"{prog}: error: out of memory ({exc or 'no details'}); the problem is too large for this "
              "machine", file=sys.stderr)
        return 2
    except Exception as exc:  # an internal error: one line, the traceback on request
        if debug:
            raise
        print(f"{prog}: internal error: {type(exc).__name__}: {exc} (run again with --debug for the traceback)",
              file=sys.stderr)
        return 1
