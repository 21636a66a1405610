"""Tests of the figures (analysis/figures.py, figures_vibrated.py), their number formatting
(analysis/formatting.py), their placement of legends and insets (analysis/plotting.py) and
the records they are given (workflow.rundir.runs_below), on synthetic runs (fast, no LAMMPS).

Each fake run has a summary.json and a series.dat whose production energies are
i.i.d. gamma variables with shape k = N/sigma_E^2 (so N Var E/<E>^2 = sigma_E^2),
preceded by equilibration rows at an absurd energy that must be dropped.
"""
import json
import math
import os
from pathlib import Path

import numpy as np
import pytest

from analysis.figures import FIGURES, homogeneous_figures
from analysis.formatting import format_like, format_measurement, format_value, format_z
from analysis.records import RunRecord
from analysis.results import summary_from_dict
from workflow.rundir import runs_below


def records(root: Path) -> list:
    """The records of the runs below ``root``, none of them damaged."""
    good, damaged = runs_below(root)
    assert damaged == []
    return good

N_PROD = 400  # production samples per run
N_EQ = 25     # equilibration rows (steps 0 .. N_EQ-1)
E_EQUIL = 1.0e6


def make_run(root: Path, name: str, *, method="dsmc", N=100, alpha=0.5, thermostat="stochastic",
             strength=0.03, seed=1, sigma_E2=1.2, sigma_E2_err=None, rng=None) -> dict:
    """Write one fake run directory; return its summary (the dict of its summary.json)."""
    rng = rng or np.random.default_rng(seed)
    run = root / name
    run.mkdir(parents=True)
    k = N / sigma_E2
    E = rng.gamma(k, 1.0 / k * N, size=N_PROD)  # mean N (T = 1 per particle, roughly)
    E_all = np.concatenate([np.full(N_EQ, E_EQUIL), E])
    step = np.arange(E_all.size)
    cols = np.column_stack([step, E_all, 2 * E_all, 3 * E_all ** 2 / N, np.zeros_like(E_all),
                            np.zeros_like(E_all), step])
    with open(run / "series.dat", "w") as fh:
        fh.write("# Time-averaged data for fix series\n# TimeStep c_mom[1] ...\n")
        np.savetxt(fh, cols)
    s2 = N * E.var() / E.mean() ** 2
    summary = {
        "kind": "homogeneous",
        "params": {"method": method, "N": N, "alpha": alpha, "thermostat": thermostat,
                   "xi2": strength if thermostat == "stochastic" else None,
                   "gamma": strength if thermostat == "gaussian" else None,
                   "d": 2, "density": 0.04, "seed": seed},
        "derived": {"equilibrate_steps": N_EQ, "sample_dt": 1.0, "thermostat_parameter": strength,
                    "T_expected": 1.0},
        "sigma_E2": s2, "sigma_E2_err": sigma_E2_err if sigma_E2_err else s2 * math.sqrt(2 / N_PROD),
        "N_f": 2 * N / s2, "N_f_err": 1.0, "mean_E": float(E.mean()), "a2": 0.0, "a2_err": 0.01,
        "n_samples": N_PROD, "tau_int": 0.5, "theory": {},
    }
    (run / "summary.json").write_text(json.dumps(summary))
    return summary


@pytest.fixture
def runs_root(tmp_path):
    root = tmp_path / "runs"
    i = 0

    def add(sub, **kw):
        nonlocal i
        i += 1
        return make_run(root / sub, f"run{i:02d}", seed=kw.pop("seed", i), **kw)

    for N in (100, 1000):
        for alpha, s2 in ((0.5, 1.14), (0.7, 1.0), (0.9, 0.95)):
            add("stochastic/deep", N=N, alpha=alpha, sigma_E2=s2)
        for alpha, s2 in ((0.5, 1.5), (0.8, 0.9)):
            if not (N == 100 and alpha == 0.5):
                add("gaussian", N=N, alpha=alpha, thermostat="gaussian", strength=0.2, sigma_E2=s2)
    add("stochastic", N=100, alpha=0.5, strength=0.3, sigma_E2=1.14)       # second noise strength
    add("stochastic", N=1000, alpha=0.5, strength=0.3, sigma_E2=1.14)
    add("md", method="md-homogeneous", N=100, alpha=0.5, sigma_E2=1.2)    # MD, open markers
    # two seeds of one parameter set, with different error bars
    two = [add("gaussian", N=100, alpha=0.5, thermostat="gaussian", strength=0.2, sigma_E2=1.5,
               seed=seed, sigma_E2_err=err) for seed, err in ((11, 0.05), (12, 0.1))]
    return root, two


def test_homogeneous_figures(runs_root, tmp_path):
    root, two = runs_root
    out = tmp_path / "figs"
    written = homogeneous_figures(records(root), out)

    for name in FIGURES:
        for ext in ("png", "pdf"):
            f = out / f"{name}.{ext}"
            assert f in written and f.stat().st_size > 0
    index = json.loads((out / "figures.json").read_text())
    assert set(index) == set(FIGURES)
    for name, entry in index.items():
        assert (out / entry["png"]).is_file() and (out / entry["pdf"]).is_file()
        assert len(entry["caption"]) > 50
    assert not list(out.glob("*.tmp"))

    # pooled sigma_E^2 of ealphacooling = inverse-variance weighted mean, computed independently
    s = np.array([r["sigma_E2"] for r in two])
    w = 1 / np.array([r["sigma_E2_err"] for r in two]) ** 2
    expected, expected_err = (w * s).sum() / w.sum(), w.sum() ** -0.5
    [pt] = [p for p in index["ealphacooling"]["data"]["points"]
            if p["method"] == "dsmc" and p["N"] == 100 and p["alpha"] == 0.5]
    assert pt["n_runs"] == 2 and pt["n_samples"] == 2 * N_PROD
    assert pt["sigma_E2"] == pytest.approx(expected, rel=1e-12)
    assert pt["sigma_E2_err"] == pytest.approx(expected_err, rel=1e-12)
    assert pt["sigma_E2"] != pytest.approx(s.mean(), rel=1e-6)  # weights matter

    # pdfs pool only the production samples (the equilibration rows at E = 1e6 are dropped)
    cool = index["figenpdfcool"]["data"]["sets"]
    assert sorted((c["N"], c["n_runs"], c["n_samples"]) for c in cool) == [
        (100, 2, 2 * N_PROD), (1000, 1, N_PROD)]
    # allrescaled: two DSMC noise strengths and one MD set, each its own marker
    sets = index["allrescaled"]["data"]["sets"]
    assert sorted((c["method"], c["strength"]) for c in sets) == [
        ("dsmc", 0.03), ("dsmc", 0.3), ("md-homogeneous", 0.03)]


def test_missing_figure_is_skipped(tmp_path):
    root = tmp_path / "runs"
    make_run(root, "only", thermostat="gaussian", strength=0.2, sigma_E2=1.5)
    out = tmp_path / "figs"
    written = homogeneous_figures(records(root), out)
    index = json.loads((out / "figures.json").read_text())
    assert set(index) == {"ealphacooling", "figenpdfcool"}
    assert sorted(p.name for p in written) == sorted(
        ["ealphacooling.png", "ealphacooling.pdf", "figenpdfcool.png", "figenpdfcool.pdf",
         "figures.json"])


def test_no_runs(tmp_path):
    (tmp_path / "empty").mkdir()
    assert runs_below(tmp_path / "empty") == ([], [])
    assert runs_below(tmp_path / "does-not-exist") == ([], [])
    assert homogeneous_figures([], tmp_path / "out") == []
    assert not (tmp_path / "out").exists()
    from analysis.figures_vibrated import (effectivedensity_scan, scan_figures,
                                                      vibrated_figures)

    with pytest.raises(TypeError, match="homogeneous_figures takes the runs' records, not a dir"):
        homogeneous_figures(tmp_path / "empty", tmp_path / "out")
    with pytest.raises(TypeError, match="scan_figures takes the runs' records"):
        scan_figures(str(tmp_path / "empty"), tmp_path / "out", "square")
    with pytest.raises(TypeError, match="effectivedensity_scan takes RunRecord items, not dict"):
        effectivedensity_scan([{"params": {}}], tmp_path / "out")
    with pytest.raises(TypeError, match="vibrated_figures takes one run's RunRecord"):
        vibrated_figures(tmp_path / "empty", tmp_path / "out")
    assert not (tmp_path / "out").exists()


def test_figures_need_no_files(tmp_path):
    """The figures take records: a summary and a series loader, no run directory."""
    root = tmp_path / "runs"
    s = make_run(root, "only", thermostat="gaussian", strength=0.2, sigma_E2=1.5)
    series = np.loadtxt(root / "only" / "series.dat")
    calls = []

    def load():
        calls.append(1)
        return series

    run = RunRecord(name="in memory", summary=summary_from_dict(s), series=load)
    for f in (root / "only").iterdir():
        f.unlink()
    written = homogeneous_figures([run], tmp_path / "figs")
    assert {p.name for p in written} >= {"ealphacooling.png", "figenpdfcool.png"}
    assert calls  # the pdf figure read the series, through the record


def test_runs_below_follows_links_once_and_names_the_damaged(tmp_path):
    root = tmp_path / "runs"
    make_run(root / "a", "r1", seed=1)
    make_run(root / "b", "r2", seed=2)
    (root / "b" / "r3").mkdir()
    (root / "b" / "r3" / "summary.json").write_text("{ garbage")
    (root / "b" / "r4").mkdir()
    (root / "b" / "r4" / "summary.json").write_text('{"no": "params"}')
    os.symlink(root / "a", root / "link")   # r1 reached twice
    os.symlink(root, root / "a" / "cycle")  # a cycle
    good, damaged = runs_below(root)
    assert [Path(r.name).name for r in good] == ["r1", "r2"]
    assert sorted(p.parent.name for p, _ in damaged) == ["r3", "r4"]
    problems = dict((p.parent.name, why) for p, why in damaged)
    assert problems["r3"].startswith("is not valid JSON") and "params" in problems["r4"]
    # the series is read when asked for, up to the planned last step
    assert good[0].series().shape == (N_EQ + N_PROD, 7)
    (root / "a" / "r1" / "series.dat").write_text("1 2 x\n")
    with pytest.raises(ValueError, match="series.dat holds a damaged row"):
        good[0].series()
    # a run directory given itself is its own record
    [own] = runs_below(root / "b" / "r2")[0]
    assert Path(own.name) == root / "b" / "r2" and own.summary.params["seed"] == 2


def test_vibrated_figures_from_a_summary(tmp_path, vibrated_summary):
    """profiles and figenpdf are drawn from a vibrated run's summary.json."""
    import json

    from analysis.figures_vibrated import vibrated_figures

    (tmp_path / "summary.json").write_text(json.dumps(dict(vibrated_summary, kind="vibrated")))
    [run] = records(tmp_path)
    files = vibrated_figures(run, tmp_path / "fig")
    names = {f.name for f in files}
    assert {"profiles.png", "profiles.pdf", "figenpdf.png", "figenpdf.pdf", "effectivedensity.png",
            "localenergypdf.pdf"} <= names
    assert all(f.stat().st_size > 0 for f in files)
    index = json.loads((tmp_path / "fig" / "figures_vibrated.json").read_text())
    assert "T0 = 0.650 ± 0.010" in index["profiles"]["caption"]


def test_scan_figure_from_summaries(tmp_path):
    import json

    from analysis.figures_vibrated import scan_figures

    for i, N in enumerate((100, 300, 1000)):
        d = tmp_path / f"run{i}"
        d.mkdir()
        d.joinpath("summary.json").write_text(json.dumps({
            "kind": "vibrated", "params": {"N": N, "H": 50.0}, "derived": {"L": 50.0},
            "N_f": 2 * N * 0.9, "N_f_err": 0.05 * N, "fit": {"T0": 0.8},
            "measured_over_theory": {"N_f_over_Nd": 0.9, "N_f_over_Nd_err": 0.05,
                                     "T_E_over_T0": 0.6, "T_E_over_T0_err": 0.03},
            "theory": {"N_f_over_Nd": 0.95, "T_E_over_T0": 0.58, "X": 0.5}}))
    files = scan_figures(records(tmp_path), tmp_path / "fig", "square")
    assert {f.name for f in files} == {"scan_square.png", "scan_square.pdf", "scan_square.json"}
    rec = json.loads((tmp_path / "fig" / "scan_square.json").read_text())
    assert rec["power_law"]["beta"] == pytest.approx(1.0, abs=1e-9)
    # the rows under the summary's names, a Measurement as x and x_err (None: no error bar)
    assert rec["rows"][0] == {"N": 100, "H": 50.0, "L": 50.0, "N_f": 180.0, "N_f_err": 5.0,
                              "N_f_over_Nd": 0.9, "N_f_over_Nd_err": 0.05, "T_E_over_T0": 0.6,
                              "T_E_over_T0_err": 0.03, "theory_N_f_over_Nd": 0.95,
                              "theory_T_E_over_T0": 0.58, "X": 0.5, "T0": 0.8, "T0_err": None,
                              "a_fit": None, "a_fit_err": None}
    assert scan_figures([], tmp_path / "fig2", "square") == []


# ---------------------------------------------------------------------------
# numbers: analysis.formatting

@pytest.mark.parametrize("value, error, text", [
    (0.98234, 0.01234, "0.982 ± 0.012"),          # error with a leading 1: two digits
    (1.5, 0.0996, "1.50 ± 0.10"),                 # the error rounds up to a new decade
    (0.5, 0.0996, "0.50 ± 0.10"),
    (1.0, 0.0095, "1.0000 ± 0.0095"),
    (-3.14159, 0.5, "-3.14 ± 0.50"),              # negative value
    (-2.5e-5, 1.5e-6, "(-2.50 ± 0.15)×10⁻⁵"),
    (0.03, 0.51, "0.03 ± 0.51"),                  # error larger than the value
    (0.003, 0.51, "0.00 ± 0.51"),
    (-0.004, 0.51, "0.00 ± 0.51"),                # no "-0.00"
    (1.234e-4, 4.5e-6, "(1.234 ± 0.045)×10⁻⁴"),   # very small
    (0.0056, 0.0012, "(5.6 ± 1.2)×10⁻³"),
    (12345.6, 230, "(1.235 ± 0.023)×10⁴"),        # very large
    (3e7, 2e7, "(3.0 ± 2.0)×10⁷"),
    (1759.3, 45.2, "1759 ± 45"),
    (0.125, 0.1, "0.13 ± 0.10"),                  # half up on the printed decimal
    (0.65, 0.0, "0.6500"),                        # error 0: no "± 0.00"
    (0.65, None, "0.6500"),                       # no error
    (0.65, float("nan"), "0.6500"),
    (0.65, float("inf"), "0.6500"),
    (0.65, -0.01, "0.650 ± 0.010"),               # a negative error is its magnitude
    (float("nan"), 0.1, "nan"),
    (None, None, "n/a"),
])
def test_format_measurement(value, error, text):
    assert format_measurement(value, error) == text


def test_format_measurement_styles_and_types():
    assert format_measurement(1.234e-4, 4.5e-6, "html") == \
        "(1.234 &plusmn; 0.045)&times;10<sup>&minus;4</sup>"
    assert format_measurement(1.234e-4, 4.5e-6, "tex") == r"(1.234 \pm 0.045)\times10^{-4}"
    assert format_measurement(0.98234, 0.01234, "html") == "0.982 &plusmn; 0.012"
    assert format_measurement(np.float64(0.98234), np.float32(0.01234)) == "0.982 ± 0.012"
    with pytest.raises(ValueError, match="style='latex' is invalid"):
        format_measurement(1.0, 0.1, "latex")
    # never an error printed as zero, whatever its size against the value
    for v, e in [(1e6, 1e-9), (1e-9, 1e6), (-7.0, 3e-12), (5.0, 0.004999)]:
        err_text = format_measurement(v, e).split("± ")[1].split(")")[0]
        assert float(err_text) != 0, (v, e)


@pytest.mark.parametrize("value, text", [
    (1.51162, "1.512"), (1759.0, "1759"), (0.000123456, "1.235×10⁻⁴"), (0, "0"),
    (9.99996, "10.00"), (-0.0123456, "-0.01235"), (123456.7, "1.235×10⁵")])
def test_format_value(value, text):
    assert format_value(value) == text


def test_format_like_and_z():
    assert format_like(0.99951, 0.063) == "1.000"   # lines up with 1.053 ± 0.063
    assert format_like(0.96732, 0.055) == "0.967"
    assert format_like(0.5, None) == "0.5000"
    assert [format_z(z) for z in (None, 1.26, -0.04, -2.96, 12.4, -340.2)] == [
        "", "+1.3", "0.0", "-3.0", "+12", "-340"]
    assert format_z(-1.5, "html") == "&minus;1.5"


# ---------------------------------------------------------------------------
# legends and insets: analysis.plotting

def test_legend_and_inset_cover_no_data(tmp_path):
    from matplotlib.transforms import Bbox

    from analysis.plotting import (add_inset, drawn_points, new_axes, place_legend,
                                             save_figure)

    x = np.linspace(0, 10, 60)
    fig, ax = new_axes("a busy figure")
    ax.errorbar(x, np.exp(-(x - 5) ** 2 / 8), yerr=0.05, fmt="o", label="data")
    ax.plot(x, np.exp(-(x - 5) ** 2 / 8), "r-", label="a theory curve with a long name")
    ins = add_inset(ax, lambda a: a.plot(x, x ** 2, label="inset"), size=(0.3, 0.3))
    leg = place_legend(ax, avoid_axes=[ins])
    renderer = fig.canvas.get_renderer()
    pts = drawn_points(ax)

    def inside(box: Bbox):
        return np.count_nonzero((pts[:, 0] > box.x0) & (pts[:, 0] < box.x1)
                                & (pts[:, 1] > box.y0) & (pts[:, 1] < box.y1))
    lbox, ibox = leg.get_window_extent(renderer), ins.get_tightbbox(renderer)
    assert inside(lbox) == 0 and inside(ibox) == 0 and not lbox.overlaps(ibox)
    png, pdf = save_figure(fig, tmp_path, "busy")
    assert png.stat().st_size > 0 and pdf.stat().st_size > 0
    # data everywhere: the legend goes below the axes, and the image grows to hold it
    fig, ax = new_axes("full")
    xx, yy = np.meshgrid(np.linspace(0, 1, 40), np.linspace(0, 1, 40))
    ax.plot(xx.ravel(), yy.ravel(), ".", label="everywhere")
    ax.set_ylim(0, 1)  # no headroom can be made: the data reach the top
    leg = place_legend(ax, headroom=())
    assert leg.get_window_extent(renderer).y1 < ax.get_window_extent(renderer).y0
    png, _ = save_figure(fig, tmp_path, "full")
    from PIL import Image

    from analysis.plotting import DPI

    tight = fig.get_tightbbox(renderer)  # inches
    below = leg.get_window_extent(renderer).transformed(fig.dpi_scale_trans.inverted())
    assert tight.y0 <= below.y0 + 1e-9  # the saved area holds the legend
    assert abs(Image.open(png).size[1] - (tight.height + 2 * 0.08) * DPI) < 3


def test_an_empty_path_has_no_points():
    """matplotlib gives an empty collection's segment as shape (0,): no point, no error (the
    covariance figures of a small vibrated run drew one)."""
    from analysis.plotting import _sample_path

    assert _sample_path(np.zeros(0)).shape == (0, 2)
    assert _sample_path(np.zeros((0, 2))).shape == (0, 2)
