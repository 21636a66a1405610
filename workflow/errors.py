"""The error rule of the ``granfluct`` command: every failure a user can cause or meet is one
line on stderr, ``granfluct: error: ...``, with an exit code that says which kind it is.

=========================  ====  ==========================================================
exception                  exit  meaning
=========================  ====  ==========================================================
ParameterError             2     a bad input (parameter, file, option): nothing was written
DamagedFileError           1     a file of a run cannot be used; the message names it
RunError                   1     a run failed or cannot go on (LAMMPS failed, a directory in
                                 use or holding another run, data missing)
OSError                    1     the system refused (no space left on device, permissions)
Interrupted                128+s SIGTERM/SIGINT: runs stopped at their restart files
=========================  ====  ==========================================================

Anything else is a bug and keeps its traceback.
"""
from __future__ import annotations

from granfluct.analysis.io import DamagedFileError

from .launch import Interrupted
from .schema import ParameterError

__all__ = ["DamagedFileError", "Interrupted", "ParameterError", "RunError", "exit_code"]


class RunError(RuntimeError):
    """A run failed or cannot go on; the message says why and what to do."""


def exit_code(exc: BaseException) -> int | None:
    """The exit code of an expected failure (None: a bug, to be shown with its traceback)."""
    if isinstance(exc, ParameterError):
        return 2
    if isinstance(exc, (DamagedFileError, RunError, OSError)):
        return 1
    if isinstance(exc, Interrupted):
        return 128 + exc.signum
    return None
