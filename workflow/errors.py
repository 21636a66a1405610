"""The error rule of the ``granfluct`` command: every failure a user can cause or meet is one
line on stderr, ``granfluct: error: ...``, with an exit code that says which kind it is.

=========================  ====  ==========================================================
exception                  exit  meaning
=========================  ====  ==========================================================
InputError                 2     a bad input (parameter, file, option): nothing was written
  ParameterError           2     the same, raised by the validators of workflow.schema
DamagedFileError           1     a file of a run cannot be used; the message names it
RunError                   1     a run failed or cannot go on (LAMMPS failed, a directory in
                                 use or holding another run, data missing)
OSError                    1     the system refused (no space left on device, permissions)
Interrupted                128+s SIGTERM/SIGINT: runs stopped at their restart files
=========================  ====  ==========================================================

Anything else is a bug and keeps its traceback: in particular a plain ``ValueError``,
``TypeError`` or ``KeyError`` is never taken for a bad input (exit 1, with the traceback).
:class:`InputError` is therefore no subclass of ``ValueError``: an ``except ValueError``
meant for a library's own errors does not swallow it, and a ``ValueError`` of a bug is not
turned into a usage error.  Raise an input error only where the input has been checked and
found bad, with the one-line message ``<name>=<value> is invalid: valid range is ...``
(:func:`workflow.schema.fail` makes it).
"""
from __future__ import annotations

from analysis.io import DamagedFileError

from .launch import Interrupted

__all__ = ["DamagedFileError", "InputError", "Interrupted", "ParameterError", "RunError",
           "exit_code"]


class InputError(Exception):
    """A bad input: a parameter, an option, a file given on the command line, an output
    directory that cannot be used.  Raised before anything is written; exit code 2."""


class ParameterError(InputError):
    """A parameter is outside its valid range (the message names it, its value and the range).

    Raised by the validators of :mod:`workflow.schema` (also importable from there)
    and by every check of an input built on them (plan, preset, sweep, study)."""


class RunError(RuntimeError):
    """A run failed or cannot go on; the message says why and what to do."""


def exit_code(exc: BaseException) -> int | None:
    """The exit code of an expected failure (None: a bug, to be shown with its traceback)."""
    if isinstance(exc, InputError):
        return 2
    if isinstance(exc, (DamagedFileError, RunError, OSError)):
        return 1
    if isinstance(exc, Interrupted):
        return 128 + exc.signum
    return None
