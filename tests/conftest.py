"""Shared helpers of the test suite: run real LAMMPS (the wheel's lmp) with the plugin."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from workflow import paths


class LammpsResult:
    def __init__(self, proc: subprocess.CompletedProcess, log: str, cwd: Path):
        self.returncode = proc.returncode
        self.stdout = proc.stdout
        self.stderr = proc.stderr
        self.log = log
        self.cwd = cwd

    def table(self, name: str) -> np.ndarray:
        """A fix ave/time or print file written in the run directory, or a series of fix
        sample/series in either format (analysis.seriesfile)."""
        from analysis import seriesfile

        if seriesfile.binary_layout(self.cwd / name) is not None:
            return seriesfile.read_rows(self.cwd / name)
        return np.loadtxt(self.cwd / name, comments="#", ndmin=2)


def keep_series_rows(path: Path, rows: int) -> None:
    """Cut a series file (either format) after its first ``rows`` rows, as a run killed
    then would have left it."""
    from analysis import seriesfile

    layout = seriesfile.binary_layout(path)
    if layout is not None:
        start, _, ncol = layout
        with open(path, "r+b") as fh:
            fh.truncate(start + rows * 8 * ncol)
        return
    lines = Path(path).read_text().splitlines(keepends=True)
    numbers = [i for i, line in enumerate(lines) if line.strip() and not line.startswith("#")]
    Path(path).write_text("".join(lines[:numbers[rows - 1] + 1] if rows else
                                  lines[:numbers[0]]))


def run_lammps(cwd: Path, script: str, np_ranks: int = 1, variables: dict | None = None,
               check: bool = True) -> LammpsResult:
    """Run ``script`` (the plugin is loaded first) in ``cwd``; raise on failure if ``check``."""
    cwd = Path(cwd)
    cwd.mkdir(parents=True, exist_ok=True)
    (cwd / "in.test").write_text(f"plugin load {paths.plugin_path()}\n" + script)
    cmd = [] if np_ranks == 1 else [str(paths.mpirun()), "-np", str(np_ranks)]
    cmd += [str(paths.lmp_executable()), "-in", "in.test", "-log", "log.lammps", "-screen", "none",
            "-nocite"]
    for k, v in (variables or {}).items():
        cmd += ["-var", k, str(v)]
    proc = subprocess.run(cmd, cwd=cwd, env=paths.lammps_environment(), capture_output=True,
                          text=True, timeout=600)
    log = (cwd / "log.lammps").read_text(errors="replace") if (cwd / "log.lammps").exists() else ""
    res = LammpsResult(proc, log, cwd)
    if check and proc.returncode != 0:
        raise AssertionError(f"LAMMPS failed (exit {proc.returncode}):\n{log[-3000:]}\n{proc.stderr[-2000:]}")
    return res


def run_cli_on_two_ranks(*args: str, timeout: float = 600) -> subprocess.CompletedProcess:
    """``mpirun -np 2 python -m granfluct ARGS``; asserts success and that both ranks took
    part (each names itself on stderr)."""
    proc = subprocess.run([str(paths.mpirun()), "-np", "2", sys.executable, "-m", "granfluct",
                           *args], capture_output=True, text=True,
                          env=paths.lammps_environment(), timeout=timeout)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "rank 0" in proc.stderr and "rank 1" in proc.stderr
    return proc


def run_script_on_two_ranks(script: str, path: Path, *args: str,
                            timeout: float) -> subprocess.CompletedProcess:
    """Write the Python ``script`` to ``path`` and run it as ``mpirun -np 2 python path ARGS``
    with the repository importable; the exit status is the caller's to check."""
    path.write_text(script)
    env = paths.lammps_environment()
    env["PYTHONPATH"] = str(paths.REPO_ROOT) + ":" + env.get("PYTHONPATH", "")
    return subprocess.run([str(paths.mpirun()), "-np", "2", sys.executable, str(path), *args],
                          capture_output=True, text=True, env=env, timeout=timeout)


@pytest.fixture
def script_on_two_ranks():
    """:func:`run_script_on_two_ranks` for tests of failures under mpirun."""
    return run_script_on_two_ranks


@pytest.fixture
def cli_on_two_ranks():
    """:func:`run_cli_on_two_ranks` for tests that run the command line under mpirun."""
    return run_cli_on_two_ranks


@pytest.fixture
def lammps(tmp_path):
    """Callable fixture: lammps(script, name='run', np_ranks=1, check=True)."""
    def _run(script: str, name: str = "run", **kw) -> LammpsResult:
        return run_lammps(tmp_path / name, script, **kw)
    return _run


@pytest.fixture
def vibrated_summary() -> dict:
    """A vibrated run's summary (what its figures read), with made-up values: N = 400 in
    H = L = 80 (20 strips of width 4), DSMC, thermal wall."""
    x = np.linspace(2, 78, 20)
    prof = {k: list(np.full(20, 0.5)) for k in ("n", "n_err", "T", "T_err", "T_x", "T_x_err",
                                              "T_y", "T_y_err", "kappa_x", "kappa_x_err",
                                              "kappa_y", "kappa_y_err")}
    prof.update(x=list(x), ell=list(np.linspace(0.1, 11, 20)), n_frames=10)
    s = {"params": {"N": 400, "H": 80.0, "alpha": 0.95, "method": "dsmc-vibrated",
                    "wall": "thermal", "A": None},
         "derived": {"L": 80.0, "dt": 1.0, "dump_dt": 1.0, "equilibrate_steps": 0,
                     "mean_free_path": 8.8, "frame_bins": 20, "frame_modes": 8},
         "profile": prof, "fit": {"T0": 0.65, "T0_err": 0.01, "ell_min": 1.0, "chi2_dof": 1.0,
                                  "rms_relative_deviation": 0.01},
         "theory": {"ell_m": 11.3, "a": 0.0103},
         "pdf_E_y": {k: list(np.full(30, 0.01)) for k in ("density_T0", "err_T0", "charfun_T0",
                                                         "gamma_same_moments_T0", "gamma_Tg_T0")}}
    s["pdf_E_y"]["E_over_T0"] = list(np.linspace(150, 250, 30))
    s["strips"] = {"x": list(x), "n_f_over_n": list(np.full(20, 0.95)),
                   "n_f_over_n_err": list(np.full(20, 0.03)), "mean_N": list(np.full(20, 20.0)),
                   "dx": 4.0, "pdf_mid": {"eps": list(np.linspace(1, 40, 30)),
                                          "density": list(np.full(30, 0.02)),
                                          "err": list(np.full(30, 0.002)),
                                          "theory": list(np.full(30, 0.02)), "mean_N": 16.0,
                                          "empty_fraction": 0.0, "empty_theory": 1e-7}}
    return s


def write_frames(path, layout, rows, steps) -> None:
    """A ``strips.dat`` as fix sample/series writes it (format binary, little-endian): its
    header line, then per frame the step and the ``layout.size`` numbers of ``rows``."""
    names = " ".join(f"c_strips[{k + 1}]" for k in range(layout.size))
    head = (f"# granfluct binary series v1, rows of {layout.size + 1} float64 little-endian: "
            f"TimeStep {names}\n").encode()
    data = np.column_stack([np.asarray(steps, dtype=float), np.asarray(rows, dtype=float)])
    Path(path).write_bytes(head + data.astype("<f8").tobytes())
