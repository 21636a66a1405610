"""What the figures and the report are given about a run: its data, not its directory.

``analysis/`` receives arrays and parameters, not paths: the workflow finds the run
directories and reads their files (``workflow.rundir.runs_below``), and hands each run over
as a :class:`RunRecord`.  Tests build records from dicts and arrays directly.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Iterable, Mapping

import numpy as np

from .results import Summary

__all__ = ["RunRecord", "no_series", "no_frames", "no_trajectory", "no_memo", "as_records"]


def no_series() -> np.ndarray:
    """The ``series`` of a record that has none (a summary alone): raises LookupError."""
    raise LookupError("this run record carries no time series")


def no_frames() -> Any:
    """The ``frames`` of a record that has none (a summary alone): raises LookupError."""
    raise LookupError("this run record carries no frames (strips.dat)")


def no_trajectory() -> tuple[Any, ...]:
    """The ``trajectory`` of a record that has none (a summary alone): raises LookupError."""
    raise LookupError("this run record carries no trajectory (H5MD copy of the dumps)")


def no_memo(name: str, params: Mapping[str, Any],
            compute: Callable[[], dict[str, Any]]) -> dict[str, Any]:
    """The ``memo`` of a record without a store: computes every time."""
    return compute()


@dataclass(frozen=True, eq=False)
class RunRecord:
    """One finished run, as the figures and the report use it.

    name : how messages name the run (the workflow gives its directory).
    summary : the run's typed summary (:class:`analysis.results.HomogeneousSummary` or
        :class:`analysis.results.VibratedSummary`: :func:`analysis.results.summary_from_dict`
        of ``summary.json``).
    series : called with no argument, returns the production time series (rows of
        step, E, ...; :func:`analysis.homogeneous.load_series`); loaded only when a figure
        needs the samples, and may raise :class:`analysis.io.DamagedFileError`.
    trajectory : called with no argument, returns ``(h5md, dump_parts)``: the path of the H5MD
        copy of the snapshots (vibrated gas) and the dump parts it copies, in the order they
        were written (:func:`analysis.vibrated.open_h5md` opens them with MDAnalysis); raises
        LookupError for a run without snapshots.
    frames : called with no argument, returns the production's frames of a vibrated run
        (:class:`analysis.strips.StripFrames` of its ``strips.dat``: the strips' sums the
        profiles and the covariances are computed from); may raise DamagedFileError.
    memo : ``memo(name, params, compute)`` returns ``compute()``, a JSON-ready dict, or the
        value it stored for this run, this ``name`` and ``params``, this summary and this
        analysis code (the workflow keeps it in the run directory: an analysis of the frames
        reads the trajectory once, not at every report); default :func:`no_memo`.
    """

    name: str
    summary: Summary = field(repr=False)
    series: Callable[[], np.ndarray] = field(default=no_series, repr=False)
    trajectory: Callable[[], tuple[Any, ...]] = field(default=no_trajectory, repr=False)
    frames: Callable[[], Any] = field(default=no_frames, repr=False)
    memo: Callable[[str, Mapping[str, Any], Callable[[], dict[str, Any]]],
                   dict[str, Any]] = field(default=no_memo, repr=False)

    def __post_init__(self) -> None:
        if not isinstance(self.summary, Summary):
            raise TypeError(f"RunRecord {self.name}: summary is a {type(self.summary).__name__}, "
                            "not a typed summary (analysis.results.summary_from_dict)")


def as_records(runs: Iterable[RunRecord] | str, what: str) -> list[RunRecord]:
    """``runs`` as a list of :class:`RunRecord`; TypeError naming ``what`` (the function
    called) when it is a path (the figures and the report read no run directory) or holds
    something else."""
    if isinstance(runs, (str, bytes)) or hasattr(runs, "__fspath__"):
        raise TypeError(f"{what} takes the runs' records, not a directory: pass "
                        "workflow.rundir.runs_below(root)[0]")
    runs = list(runs)
    wrong = [type(r).__name__ for r in runs if not isinstance(r, RunRecord)]
    if wrong:
        raise TypeError(f"{what} takes RunRecord items, not {wrong[0]}")
    return runs
