"""Where things are: the LAMMPS wheel, its executable, the plugin, the input scripts.

Everything is derived from the running interpreter (the project's venv) and the
repository layout, so a clone works wherever it is checked out.  Two environment
variables override the defaults: ``GRANFLUCT_PLUGIN`` (path of
``granfluctplugin.so``) and ``GRANFLUCT_LMP`` (a LAMMPS executable of the same
version, e.g. a cluster build).
"""
from __future__ import annotations

import importlib.util
import os
import sys
from pathlib import Path

from .errors import RunError

REPO_ROOT = Path(__file__).resolve().parents[1]
INPUTS_DIR = REPO_ROOT / "lammps_inputs"


def lammps_package_dir() -> Path:
    """Directory of the ``lammps`` wheel (holds ``lmp``, ``liblammps.so.0``, headers)."""
    spec = importlib.util.find_spec("lammps")
    if spec is None or spec.origin is None:
        raise RunError("the lammps package is not installed in this interpreter; run `make setup`")
    return Path(spec.origin).parent


def lmp_executable() -> Path:
    """The LAMMPS executable (``GRANFLUCT_LMP`` or the wheel's ``lmp``)."""
    exe = Path(os.environ.get("GRANFLUCT_LMP", lammps_package_dir() / "lmp")).resolve()
    if not exe.exists():
        raise RunError(f"LAMMPS executable {exe} not found; run `make setup`")
    return exe


def plugin_path() -> Path:
    """The granfluct LAMMPS plugin (``GRANFLUCT_PLUGIN`` or ``build/granfluctplugin.so``)."""
    path = Path(os.environ.get("GRANFLUCT_PLUGIN", REPO_ROOT / "build" / "granfluctplugin.so")).resolve()
    if not path.exists():
        raise RunError(f"plugin {path} not found; build it with `make plugin`")
    return path


def mpirun() -> Path:
    """The ``mpirun`` of the venv's MPICH (the MPI that the wheel was linked against)."""
    return Path(sys.prefix) / "bin" / "mpirun"


def lammps_environment() -> dict:
    """Environment for a LAMMPS child process: the venv's libmpi on the loader path, one thread."""
    env = dict(os.environ)
    lib = str(Path(sys.prefix) / "lib")
    env["LD_LIBRARY_PATH"] = lib + (":" + env["LD_LIBRARY_PATH"] if env.get("LD_LIBRARY_PATH") else "")
    env.setdefault("OMP_NUM_THREADS", "1")
    # the plugin is loaded explicitly by every input; no autoload from elsewhere
    env.pop("LAMMPS_PLUGIN_PATH", None)
    # a sweep rank started by mpirun must not hand its process-manager connection to
    # the LAMMPS it launches (that child starts its own MPI, singleton or mpirun)
    for k in [k for k in env if k.startswith(("PMI_", "PMIX_", "HYDRA_", "OMPI_", "MPI_LOCALRANKID"))]:
        del env[k]
    return env
