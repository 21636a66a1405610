"""Provenance of a run: code and LAMMPS versions, plugin hash, host, time.

The *simulation code hash* (plugin sources and the run's LAMMPS input template), the hash
of the plugin binary actually loaded and the LAMMPS version enter the run-cache key:
changing the C++, an input script, the build or ``GRANFLUCT_PLUGIN`` / ``GRANFLUCT_LMP``
reruns the simulations (a run is never reused or resumed with another binary); changing
only the Python analysis does not (summaries are recomputed from the stored data).
"""
from __future__ import annotations

import functools
import hashlib
import platform
import re
import subprocess
import sys
from importlib import metadata
from pathlib import Path

from . import paths

GRANFLUCT_VERSION = metadata.version("granfluct")


def _sha256(files) -> str:
    h = hashlib.sha256()
    for f in sorted(files):
        h.update(Path(f).name.encode())
        h.update(Path(f).read_bytes())
    return h.hexdigest()


@functools.lru_cache(maxsize=None)
def simulation_code_hash(template: str) -> str:
    """Hash of src_fix/* and of the run's input template: what determines its numbers."""
    files = list((paths.REPO_ROOT / "src_fix").glob("*.[ch]*")) + [paths.INPUTS_DIR / template]
    return _sha256(files)[:16]


@functools.lru_cache(maxsize=1)
def analysis_code_hash() -> str:
    """Hash of analysis/*.py: a summary computed by other analysis code is recomputed."""
    return _sha256(list((paths.REPO_ROOT / "analysis").glob("*.py")))[:16]


@functools.lru_cache(maxsize=None)
def _file_hash(path: str, mtime_ns: int, size: int) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]


def plugin_binary_hash() -> str:
    """sha256 (16 hex digits) of the plugin binary the runs load (``paths.plugin_path``)."""
    p = paths.plugin_path()
    st = p.stat()
    return _file_hash(str(p), st.st_mtime_ns, st.st_size)


def code_version(template: str) -> str:
    """Version string entering the cache key: package version, simulation code hash, the
    hash of the plugin binary and the LAMMPS version."""
    return (f"{GRANFLUCT_VERSION}+{simulation_code_hash(template)}+plugin:{plugin_binary_hash()}"
            f"+lammps:{lammps_version()}")


def lammps_version() -> str:
    """Version line of the LAMMPS executable (e.g. '22 Jul 2025 - Update 4')."""
    return _lammps_version(str(paths.lmp_executable()))


@functools.lru_cache(maxsize=None)
def _lammps_version(exe: str) -> str:
    out = subprocess.run([exe, "-h"], capture_output=True, text=True,
                         env=paths.lammps_environment(), check=True).stdout
    m = re.search(r"Simulator - (.+)", out)
    return m.group(1).strip() if m else "unknown"


def git_commit() -> str:
    """Commit of the repository, with '-dirty' when tracked files are modified."""
    try:
        root = str(paths.REPO_ROOT)
        rev = subprocess.run(["git", "-C", root, "rev-parse", "HEAD"], capture_output=True,
                             text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", root, "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, check=True).stdout.strip()
        return rev + ("-dirty" if dirty else "")
    except (subprocess.CalledProcessError, FileNotFoundError):
        return "unknown"


def collect(np_ranks: int, template: str) -> dict:
    """Everything needed to say where a number came from."""
    plugin = paths.plugin_path()
    return {
        "granfluct_version": GRANFLUCT_VERSION,
        "simulation_code_hash": simulation_code_hash(template),
        "analysis_code_hash": analysis_code_hash(),
        "git_commit": git_commit(),
        "lammps_version": lammps_version(),
        "lammps_executable": str(paths.lmp_executable()),
        "plugin": str(plugin),
        "plugin_sha256": plugin_binary_hash(),
        "python": sys.version.split()[0],
        "numpy": metadata.version("numpy"),
        "scipy": metadata.version("scipy"),
        "host": platform.node(),
        "mpi_ranks": np_ranks,
    }
