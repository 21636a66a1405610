"""LAMMPS child processes that never outlive granfluct, and clean stops on SIGTERM/SIGINT.

Every LAMMPS (or ``mpirun``) the workflow starts goes through :func:`start`:

* it is started through a two-line trampoline that sets the Linux parent-death signal
  (``prctl(PR_SET_PDEATHSIG, SIGKILL)``) and then ``exec``s LAMMPS, so the child is
  killed when the granfluct thread that waits for it dies, however it dies (SIGKILL
  included).  Doing it in a trampoline, not in ``preexec_fn``, keeps the fork safe in a
  process with threads (the sweep's);
* it inherits the descriptor of its run directory's lock (:class:`workflow.rundir.RunLock`),
  so the lock is held as long as any process of the run lives;
* it is registered, so that :func:`stop_all` (called by the SIGTERM/SIGINT handler of the
  ``granfluct`` command) stops every running LAMMPS and no new one starts.  A stopped run
  keeps its restart files and its series up to them: the same command resumes it.
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading

# prctl(PR_SET_PDEATHSIG = 1, SIGKILL); exit 70 if the parent already died before the prctl
_TRAMPOLINE = ("import ctypes,os,sys\n"
               "ctypes.CDLL(None,use_errno=True).prctl(1,9,0,0,0)\n"
               "os.getppid()==int(sys.argv[1]) or os._exit(70)\n"
               "os.execv(sys.argv[2],sys.argv[2:])")

_children: set = set()
_guard = threading.RLock()  # re-entrant: the signal handler may interrupt start()
_stopping = threading.Event()


class Interrupted(BaseException):
    """The command received SIGTERM or SIGINT (a BaseException, like KeyboardInterrupt, so
    that no ``except Exception`` swallows it)."""

    def __init__(self, signum: int):
        self.signum = signum
        super().__init__(signal.Signals(signum).name)


class Stopped(RuntimeError):
    """A launch was refused or ended because the command is stopping."""


def start(cmd: list[str], cwd, env: dict, keep_fds=(), stdout=None, stderr=None) -> subprocess.Popen:
    """Start ``cmd`` as a registered child that dies with this process (see module doc)."""
    with _guard:
        if _stopping.is_set():
            raise Stopped("granfluct is stopping: no new LAMMPS is started")
        proc = subprocess.Popen([sys.executable, "-I", "-S", "-c", _TRAMPOLINE, str(os.getpid()),
                                 *cmd], cwd=cwd, env=env, pass_fds=tuple(keep_fds),
                                stdout=stdout, stderr=stderr, text=True)
        _children.add(proc)
    return proc


#: seconds between two calls of the ``tick`` of :func:`wait`
TICK_SECONDS = 1.0


def wait(proc: subprocess.Popen, tick=None) -> tuple[int, str, str]:
    """Wait for a child of :func:`start`; returns (exit code, stdout, stderr).

    Parameters
    ----------
    proc : subprocess.Popen
        A child of :func:`start`.
    tick : callable, optional
        Called without arguments about every ``TICK_SECONDS`` while the child runs (e.g.
        :meth:`workflow.progress.RunMeter.tick`).  Display only: an ``Exception`` it raises
        is ignored; :class:`Interrupted` (the signal handler's) goes through as before.
    """
    try:
        while True:
            try:
                out, err = proc.communicate(timeout=None if tick is None else TICK_SECONDS)
                break
            except subprocess.TimeoutExpired:  # retrying communicate loses no output
                try:
                    tick()
                except Exception:
                    pass
    finally:
        with _guard:
            _children.discard(proc)
    return proc.returncode, out or "", err or ""


def stopping() -> bool:
    return _stopping.is_set()


def stop_all(signum: int = signal.SIGTERM) -> None:
    """Stop every registered child (``signum``; SIGKILL after 5 s) and refuse new ones."""
    with _guard:
        _stopping.set()
        procs = list(_children)
    for p in procs:
        try:
            p.send_signal(signum)
        except ProcessLookupError:
            pass
    for p in procs:
        try:
            p.wait(timeout=5)
        except subprocess.TimeoutExpired:
            p.kill()


def install_signal_handlers() -> None:
    """SIGTERM and SIGINT stop every LAMMPS child, then raise :class:`Interrupted` in the
    main thread (the ``granfluct`` command prints one line and exits 128 + signal)."""
    def handler(signum, frame):
        stop_all(signal.SIGTERM)
        raise Interrupted(signum)

    for s in (signal.SIGTERM, signal.SIGINT):
        signal.signal(s, handler)
