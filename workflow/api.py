"""The Python API: run a system, open a run directory, sweep a grid.

>>> import granfluct
>>> r = granfluct.run("dsmc", out="runs/a", N=100, alpha=0.9, thermostat="gaussian",
...                   seed=1, production=2000)      # doctest: +SKIP
>>> print(r.summary.sigma_E2, r.summary.theory.sigma_E2_brey_finiteN)  # doctest: +SKIP
>>> E = r.series()["E"]                                             # doctest: +SKIP

The command line is made of these functions (``granfluct run`` is :func:`run`,
``granfluct sweep`` is :func:`sweep`).  Parameters are those of
:class:`workflow.schema.HomogeneousParameters` and
:class:`workflow.schema.VibratedParameters`, validated before anything is written
(a bad one raises :class:`workflow.schema.ParameterError` naming it); a finished
run with the same parameters is reused, an interrupted one resumed.
"""
from __future__ import annotations

from pathlib import Path

from analysis import results, seriesfile

from . import rundir
from .errors import RunError
from .io import DamagedFileError
from .plan import Plan
from .schema import (VIBRATED_METHODS, ParameterError, check_bool, check_path, fail,
                     run_from_mapping)

__all__ = ["Run", "open_run", "run", "sweep"]


class Run:
    """A run directory and what it holds.

    Use :func:`run` or :func:`open_run` to get one.

    Attributes
    ----------
    path : Path
        The run directory.
    params : HomogeneousParameters or VibratedParameters
        The validated parameters (:mod:`workflow.schema`).
    plan : Plan
        LAMMPS variables and derived times (:mod:`workflow.plan`).
    """

    def __init__(self, path):
        check_path("path", path)
        self.directory = rundir.RunDirectory(path)
        if not self.directory.exists():
            fail("path", str(path), f"a granfluct run directory (one holding {rundir.RUN_JSON})")
        self.path = self.directory.path
        meta = self.directory.meta()
        self._meta = meta
        try:
            self.params = run_from_mapping(meta["params"])
        except ParameterError as exc:
            raise DamagedFileError(self.directory.meta_file, "holds parameters this "
                                          f"version cannot read ({exc})") from None
        try:
            self.plan = Plan.from_meta(meta)
        except (results.SchemaError, KeyError, TypeError, ValueError) as exc:
            raise DamagedFileError(self.directory.meta_file, "holds a plan this version "
                                   f"cannot read ({exc})") from None

    def __repr__(self) -> str:
        return f"Run({str(self.path)!r}: {self.params.label()}, {self.status})"

    @property
    def kind(self) -> str:
        """"homogeneous" or "vibrated"."""
        return results.kind_of_method(self.params.method)

    @property
    def status(self) -> str:
        """The state of the directory: one of :data:`workflow.rundir.STATES`
        (``finished`` when its summary is current)."""
        return self.directory.state()["state"]

    @property
    def summary(self):
        """The typed results (:class:`~analysis.results.HomogeneousSummary` or
        :class:`~analysis.results.VibratedSummary`): values with errors and units.

        RunError when the run has no current summary (see :attr:`status`; the same
        :func:`run` call finishes it).
        """
        data = self.directory.current_summary(self._meta["key"])
        if data is None:
            state = self.directory.state()
            raise RunError(f"{self.path} has no current summary (status {state['state']}: "
                           f"{state['detail']}); granfluct.run with its parameters finishes it")
        return results.summary_from_dict(data)

    def series(self) -> results.Series:
        """The time series (``series.dat``) as named columns; ``.production`` marks the rows
        the statistics use.

        DamagedFileError naming the file when the series is not what LAMMPS wrote (its seal,
        once LAMMPS has finished) or holds values that are not finite.  The series of a run
        still running or interrupted is read as it stands (nothing is sealed yet)."""
        from analysis.homogeneous import load_series, production_window

        rundir.check_data(self.path)  # as sealed when LAMMPS finished (if it has)
        derived = self.plan.derived
        last = rundir.target_step(self._meta)
        data = load_series(self.directory.series_file, last)
        production = production_window(data[:, 0], derived.equilibrate_steps, last)
        return results.Series(data, seriesfile.columns(derived.template), derived.dt,
                              production)

    def _vibrated(self, what: str):
        if self.kind != "vibrated":
            raise RunError(f"{self.path} is a homogeneous run ({self.params.method}): it has no "
                           f"{what}; they belong to the runs of the vibrated gas "
                           f"({', '.join(VIBRATED_METHODS)})")
        return self.summary

    def profiles(self) -> results.Profile:
        """Density and temperature profiles across the gap (vibrated gas)."""
        return self._vibrated("profiles").profile

    def strips(self) -> results.Strips:
        """Strip numbers, N_f of the strip energies, the middle strip's pdf (vibrated gas)."""
        return self._vibrated("strips").strips


def run(method: str, out, *, force: bool = False, **params) -> Run:
    """Run one system in ``out`` (reusing a finished run, resuming an interrupted one).

    Parameters
    ----------
    method : {"dsmc", "md-homogeneous", "edmd-homogeneous", "dsmc-vibrated", "md-vibrated",
              "edmd-vibrated"}
    out : path-like
        The run directory: new, empty, or this run's.
    force : bool
        Simulate again even if the run is finished.
    **params
        The run's parameters (N, alpha, thermostat, seed, production, ...; see
        :class:`~workflow.schema.HomogeneousParameters`,
        :class:`~workflow.schema.VibratedParameters`).

    Returns
    -------
    Run
    """
    from .checks import check_output_dir, check_runs
    from .runner import run_system

    check_path("out", out)
    check_bool("force", force)
    spec = run_from_mapping(dict(params, method=method))
    check_output_dir("out", out, owned=False)  # a run directory: rundir.check_directory
    plans = check_runs([spec])  # the plan, made once (workflow.plan), within its bounds
    run_system(spec, Path(out), force=force, plan=plans[0])
    return Run(out)


def open_run(path) -> Run:
    """The run in the directory ``path`` (finished or not; see :attr:`Run.status`).

    ParameterError when ``path`` is not a run directory; DamagedFileError naming the file
    when its ``run.json`` cannot be read.
    """
    return Run(path)


def sweep(base: dict, grid: dict, out, *, jobs: int | None = None, note=None) -> list[Run]:
    """Run the Cartesian product of ``grid`` over ``base`` (homogeneous gas) below ``out``.

    Parameters
    ----------
    base : dict
        Parameters shared by every run (as for :func:`run`, with ``method``).
    grid : dict
        Parameter name -> list of values (``alpha``, ``N``, ``xi2``, ``gamma``, ``seed``,
        ``thermostat``, ``method``, ``d``, ``density``).
    out : path-like
        Root directory; each run goes to a subdirectory named by its parameters and key.
    jobs : int, optional
        Runs at once (default: the number of cores; under mpirun, one per rank).
    note : callable, optional
        Called with a line saying how many runs the grid gave, before they start.

    Returns
    -------
    list of Run
        In the order of the grid's expansion.  A failed run does not stop the others; they
        are reported together (RunError) at the end.
    """
    from .checks import check_jobs, check_output_dir, check_runs
    from .sweep import expand_grid, run_dir, run_sweep

    jobs = check_jobs(jobs)
    check_path("out", out)
    if note is not None and not callable(note):
        fail("note", note, "None or a callable taking one str (a line to print)")
    check_output_dir("out", out)
    runs = expand_grid(base, grid)
    plans = check_runs(runs, context=lambda r: f"sweep run {r.label()}")
    if note is not None:
        note(f"{len(runs)} runs in {out}")
    run_sweep(runs, Path(out), jobs=jobs, plans=plans)
    return [Run(run_dir(out, r)) for r in runs]
