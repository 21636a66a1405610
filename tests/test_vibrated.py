"""The vibrated-gas analysis: H5MD ingest round trip, profiles, the l scale, the T0 fit."""
from __future__ import annotations

import gzip

import h5py
import numpy as np
import pytest

from analysis import seriesfile, theory
from analysis.results import Derived
from analysis.vibrated import ell_transform, fit_T0, ingest_h5md, profiles, read_h5md_attrs
from workflow.runner import run_lammps
from workflow.plan import lammps_variables
from workflow.schema import ParameterError, VibratedParameters


def small_run(**kw):
    base = dict(method="dsmc-vibrated", N=200, H=40.0, alpha=0.9, wall="thermal", seed=2,
                production=60.0, equilibrate=0.0, sample_every=0.5, dump_every=2.0)
    base.update(kw)
    return VibratedParameters(**base)


@pytest.mark.parametrize("kw, name", [
    ({"wall": "shaker"}, "wall='shaker'"), ({"H": 1.0}, "H=1.0"), ({"density": 0.5}, "density=0.5"),
    ({"wall": "sawtooth"}, "V=None"), ({"V": 1.0}, "V=1.0"), ({"wall": "sine", "A": 0.1}, "omega is required"),
    ({"alpha_w": 0.0}, "alpha_w=0.0"), ({"cell_width": 0.5}, "cell_width=0.5"),
    ({"np": 2, "cell_shape": "slab"}, "np=2"),  # 57 slabs ({"method": "vibrated"}, "method='vibrated'"), ({"enskog": "yes"}, "enskog"),
])
def test_vibrated_parameters_validated(kw, name):
    with pytest.raises(ParameterError, match=name.replace("(", r"\(")):
        small_run(**kw)


def test_ell_transform_uniform_density():
    """A uniform density n0 over 0 < x < H: l = c_2 n0 x and l_m = c_2 N/L (eq. lscale)."""
    H, nb, n0 = 50.0, 25, 0.04
    dx = H / nb
    x = (np.arange(nb) + 0.5) * dx
    ell, ell_m = ell_transform(x, np.full(nb, n0), dx)
    c2 = 2 * np.sqrt(2)
    np.testing.assert_allclose(ell, c2 * n0 * x, rtol=1e-14)
    L = 30.0
    assert ell_m == pytest.approx(theory.ell_max(n0 * H * L, L, 2), rel=1e-14)
    with pytest.raises(ValueError, match="n must"):
        ell_transform(x, -np.ones(nb), dx)


def test_fit_T0_recovers_the_wall_temperature():
    """Synthetic profile T0 f(l) with Gaussian noise: the fit returns T0 within its error."""
    rng = np.random.default_rng(4)
    alpha, ell_m, T0 = 0.99, 28.28, 1.7
    ell = np.linspace(0.2, ell_m - 0.2, 60)
    T_true = theory.temperature_profile(ell, T0, alpha, ell_m, 2)
    err = 0.01 * T_true
    fits = []
    for _ in range(200):
        T = T_true + err * rng.normal(size=ell.size)
        fits.append(fit_T0(ell, T, err, alpha, ell_m))
    T0s = np.array([f["T0"] for f in fits])
    # unbiased, and the reported error is the scatter of the estimate
    assert abs(T0s.mean() - T0) < 4 * T0s.std() / np.sqrt(len(T0s))
    assert np.std(T0s) == pytest.approx(fits[0]["T0_err"], rel=0.15)
    assert np.mean([f["chi2_dof"] for f in fits]) == pytest.approx(1.0, abs=0.1)
    with pytest.raises(ValueError, match="usable bins"):
        fit_T0(ell[:2], T_true[:2], err[:2], alpha, ell_m)


@pytest.fixture(scope="module")
def short_vibrated_run(tmp_path_factory):
    """A short DSMC run of the vibrated gas: its directory, parameters, derived values."""
    out = tmp_path_factory.mktemp("vib")
    run = small_run()
    variables, derived = lammps_variables(run)
    from workflow import paths
    import shutil
    shutil.copyfile(paths.INPUTS_DIR / run.template, out / "in.lammps")
    run_lammps(out, 1, variables)
    return out, run, Derived.from_dict(derived)


def test_h5md_ingest_round_trip(short_vibrated_run):
    out, run, derived = short_vibrated_run
    h5 = ingest_h5md(out / "dump.lammpstrj.gz", out / "traj.h5md", {"params": run.as_dict()})
    assert read_h5md_attrs(h5)["params"]["N"] == run.N
    # the last frame of the text dump, sorted by id, against the H5MD copy
    lines = gzip.open(out / "dump.lammpstrj.gz", "rt").read().splitlines()
    n_frames = sum(1 for ln in lines if ln.startswith("ITEM: TIMESTEP"))
    last = np.array([list(map(float, ln.split())) for ln in lines[-run.N:]])
    with h5py.File(h5, "r") as f:
        pos = f["particles/trajectory/position/value"]
        vel = f["particles/trajectory/velocity/value"]
        assert pos.shape == (n_frames, run.N, 3)
        np.testing.assert_allclose(pos[-1][:, 0], last[:, 2], rtol=1e-6, atol=1e-5)  # xlo = 0
        np.testing.assert_allclose(vel[-1][:, :2], last[:, 5:7], rtol=1e-6, atol=1e-6)
    assert not list(out.glob(".traj.h5md.*"))  # no temporary file left


def test_profiles_conserve_particles_and_match_the_dump(short_vibrated_run):
    out, run, derived = short_vibrated_run
    h5 = out / "traj.h5md"
    if not h5.exists():
        ingest_h5md(out / "dump.lammpstrj.gz", h5, {})
    nb = 20
    prof = profiles(h5, out / "dump.lammpstrj.gz", run.H, run.L, nb, 0.0)
    dx = run.H / nb
    # every frame holds N disks between the walls
    assert np.sum(prof.n) * dx * run.L == pytest.approx(run.N, rel=1e-12)
    assert np.all(prof.T > 0) and prof.n_frames >= 10
    # mean temperature of the profile equals <E>/N over the same frames (density-weighted)
    lines = gzip.open(out / "dump.lammpstrj.gz", "rt").read().splitlines()
    v2 = [float(ln.split()[5]) ** 2 + float(ln.split()[6]) ** 2 for ln in lines
          if len(ln.split()) == 8 and not ln.startswith("ITEM")]
    assert np.sum(prof.n * prof.T) * dx * run.L / run.N == pytest.approx(np.mean(v2) / 2, rel=1e-5)


def test_energy_y_pdf_flat_profile_is_the_chi2_law():
    """Nearly elastic, thin gas: flat profile, so the charfun model equals chi^2_N at T0.

    Checks the plumbing of E_y = sum v_y^2 (no 1/2): P(E_y) = P_1(E_y/2)/2 with the
    d = 1 characteristic function, against the chi^2 law of T_g and N.
    """
    from analysis import estimators
    from analysis.vibrated import energy_y_pdf

    rng = np.random.default_rng(8)
    N, T0, alpha, ell_m = 50, 1.3, 0.99999, 0.05   # X = sqrt(a) l_m ~ 1e-4: T flat to 1e-8
    Ey = rng.gamma(N / 2.0, 2.0 * T0, size=200_000)
    st = estimators.energy_statistics(Ey, N, 1, dof=N)
    q = energy_y_pdf(Ey, T0, alpha, ell_m, N, st, tau=st["tau_int"])
    exact = np.array([__import__("scipy").stats.gamma(N / 2.0, scale=2 * T0).pdf(e * T0) * T0
                      for e in q["E_over_T0"]])
    np.testing.assert_allclose(q["charfun_T0"], exact, rtol=1e-5, atol=1e-9)
    # the histogram agrees with the exact law within its error bars (chi^2 per bin ~ 1)
    dens, err = np.array(q["density_T0"]), np.array(q["err_T0"])
    ok = err > 0
    assert np.mean(((dens - exact)[ok] / err[ok]) ** 2) < 2.0


def test_energy_cumulants_flat_profile():
    """eq. (energymom) with (p-1)!: a flat profile gives the gamma cumulants (p-1)! (N d/2) T0^p."""
    from analysis.vibrated import energy_cumulants

    N, d, T0 = 100, 2, 0.7
    E = np.random.default_rng(3).gamma(N * d / 2.0, T0, size=10)  # values unused by the theory
    stats = {"mean_E": 1.0, "mean_E_err": 0.1, "var_E": 1.0, "var_E_err": 0.1}
    c = energy_cumulants(E, T0, 0.99999, 0.05, N, d, stats)
    for p, fact in ((1, 1), (2, 1), (3, 2)):
        assert c["theory"][str(p)] == pytest.approx(fact * N * d / 2 * T0**p, rel=1e-6)


def test_fit_T0_a_recovers_both_parameters():
    from analysis.vibrated import fit_T0_a

    rng = np.random.default_rng(11)
    ell_m, T0, a = 28.28, 0.9, 0.0017
    ell = np.linspace(0.2, ell_m - 0.2, 60)
    T_true = T0 * (np.cosh(np.sqrt(a) * (ell_m - ell)) / np.cosh(np.sqrt(a) * ell_m)) ** 2
    err = 0.005 * T_true
    res = [fit_T0_a(ell, T_true + err * rng.normal(size=ell.size), err, ell_m, 0.002)
           for _ in range(100)]
    a_fit = np.array([r["a"] for r in res])
    assert abs(a_fit.mean() - a) < 4 * a_fit.std() / 10
    assert a_fit.std() == pytest.approx(res[0]["a_err"], rel=0.25)


def test_strips_on_the_short_run(short_vibrated_run):
    """Strip statistics: <N_s> sums to N; the kept strip's pdf is normalised with its empty weight."""
    from analysis.vibrated import strip_pdf

    out, run, derived = short_vibrated_run
    h5 = out / "traj.h5md"
    if not h5.exists():
        ingest_h5md(out / "dump.lammpstrj.gz", h5, {})
    st = profiles(h5, out / "dump.lammpstrj.gz", run.H, run.L, 10, 0.0)
    assert np.sum(st.mean_N) == pytest.approx(run.N, rel=1e-12)
    q = strip_pdf(st.eps_keep, float(st.mean_N[5]), 1.0)
    width = np.diff(q["eps"])[0]
    assert np.sum(q["density"]) * width + q["empty_fraction"] == pytest.approx(1.0, abs=0.02)


def test_strip_statistics_of_an_uncorrelated_gas():
    """Uniform, uncorrelated disks with Maxwellian velocities (in-memory MDAnalysis trajectory):
    LayerAnalysis gives n_f/n = 1 (eq. localcumulant) within its errors, and the strip pdf
    follows eq. (pdfstripe2) with the empty weight e^{-<N>} (correction C3, docs/theory.md)."""
    import MDAnalysis as mda
    from MDAnalysis.coordinates.memory import MemoryReader

    from analysis.vibrated import LayerAnalysis, strip_pdf

    rng = np.random.default_rng(21)
    n_atoms, frames, H, T, nbins = 60, 4000, 20.0, 0.8, 20   # <N> = 3 per strip
    pos = np.zeros((frames, n_atoms, 3), dtype=np.float32)
    pos[:, :, 0] = rng.uniform(0, H, size=(frames, n_atoms))
    vel = np.zeros_like(pos)
    vel[:, :, :2] = rng.normal(0, np.sqrt(T), size=(frames, n_atoms, 2))
    u = mda.Universe.empty(n_atoms, trajectory=False, velocities=True)
    u.load_new(pos, format=MemoryReader, velocities=vel)
    r = LayerAnalysis(u.atoms, H, 1.0, nbins=nbins, keep=7).run().results
    # the profile part: uniform density and the Maxwellian temperature, kurtosis 0
    assert np.all(np.abs((r.T - T) / r.T_err) < 5)
    assert np.all(np.abs(r.kappa_x / r.kappa_x_err) < 5)
    # N is fixed, so N_s is binomial (p = 1/nbins), not Poisson: Var(eps) = <N> T^2 (2 - p)
    # in 2D and n_f/n = 2/(2 - p) exactly (1 for a Poisson strip, eq. localcumulant)
    expected = 2.0 / (2.0 - 1.0 / nbins)
    z = (r.n_f_over_n - expected) / r.n_f_over_n_err
    assert np.all(np.abs(z) < 5) and abs(np.mean(z)) < 5 / np.sqrt(nbins)
    q = strip_pdf(r.eps_keep, float(r.mean_N[7]), T)
    assert q["empty_fraction"] == pytest.approx(q["empty_theory"], abs=0.02)
    dens, err, th = map(np.array, (q["density"], q["err"], q["theory"]))
    ok = err > 0
    assert np.mean(((dens - th)[ok] / err[ok]) ** 2) < 2.0


def test_fit_power_law_recovers_exponent():
    from analysis.vibrated import fit_power_law

    rng = np.random.default_rng(2)
    N = np.array([100, 300, 1000, 3000, 10000.0])
    y = 3.0 * N**0.5
    err = 0.03 * y
    betas = [fit_power_law(N, y * (1 + 0.03 * rng.normal(size=N.size)), err)["beta"]
             for _ in range(300)]
    r = fit_power_law(N, y, err)
    assert r["beta"] == pytest.approx(0.5, abs=1e-12)
    assert np.std(betas) == pytest.approx(r["beta_err"], rel=0.15)
    with pytest.raises(ValueError):
        fit_power_law([1], [1], [1])


def test_resumed_vibrated_run_keeps_every_frame_once(tmp_path):
    """A vibrated run interrupted after a restart file and resumed: the first dump part, then
    the resume's part, which repeats the frames after the restart step; the H5MD copy has
    every dumped step once, equal to the uninterrupted run's, and so do the numbers."""
    from workflow.runner import run_system

    run = small_run(production=4000.0, sample_every=0.5, dump_every=20.0,
                    restart_every=800.0)
    ref = tmp_path / "ref"
    run_system(run, ref)
    cut = tmp_path / "cut"
    run_system(run, cut)
    for f in ("summary.json", "restart.final", "lammps.done.json", "traj.h5md"):
        (cut / f).unlink()
    newer = max((cut / "restart.1", cut / "restart.2"), key=lambda f: f.stat().st_mtime)
    newer.unlink()  # resume from the older rolling restart: frames to drop
    resumed = run_system(run, cut)
    assert any(p.name.startswith("log.resume") for p in cut.iterdir())
    from workflow.rundir import dump_parts

    parts = dump_parts(cut)
    assert len(parts) == 2 and parts[1].name.startswith("dump.resume.")
    n_dumped = sum(gzip.open(p, "rt").read().count("ITEM: TIMESTEP") for p in parts)
    with h5py.File(ref / "traj.h5md", "r") as a, h5py.File(cut / "traj.h5md", "r") as b:
        pa, pb = a["particles/trajectory/position/value"], b["particles/trajectory/position/value"]
        assert pb.shape == pa.shape and n_dumped > pa.shape[0]
        np.testing.assert_array_equal(pb[...], pa[...])
    ref_summary = run_system(run, ref)
    assert resumed["sigma_E2"] == ref_summary["sigma_E2"]
    assert resumed["fit"]["T0"] == ref_summary["fit"]["T0"]


def test_fixed_strip_equals_the_bins_it_spans(short_vibrated_run):
    """A strip given by (centre, width) that coincides with bins 4-5 of 10 holds, frame by
    frame, exactly the disks and energy of those bins; a bad strip is rejected."""
    out, run, derived = short_vibrated_run
    h5 = out / "traj.h5md"
    if not h5.exists():
        ingest_h5md(out / "dump.lammpstrj.gz", h5, {})
    dx = run.H / 10
    st = profiles(h5, out / "dump.lammpstrj.gz", run.H, run.L, 10, 0.0, keep=4,
                  strip=(5 * dx, 2 * dx - 1e-9))
    st5 = profiles(h5, out / "dump.lammpstrj.gz", run.H, run.L, 10, 0.0, keep=5)
    np.testing.assert_allclose(st.eps_strip, st.eps_keep + st5.eps_keep, rtol=1e-9)
    assert np.mean(st.N_strip) == pytest.approx(st.mean_N[4] + st.mean_N[5], rel=1e-12)
    with pytest.raises(ValueError, match="strip="):
        profiles(h5, out / "dump.lammpstrj.gz", run.H, run.L, 10, 0.0, strip=(run.H / 2, 0.0))


# ---------------------------------------------------------------------------
# the error bars of the profiles: the one blocked jackknife, blocks of 10 tau_int

def correlated_gas(frames, n_atoms=60, H=20.0, T=0.8, phi=0.9, seed=5):
    """An in-memory 2D trajectory whose frames are correlated: every disk's x (uniform in
    (0, H) through the normal cdf) and its velocity components follow Gaussian AR(1)
    processes in the frame index with coefficient ``phi`` (stationary, Maxwellian at T).
    v^2 then has tau_int = (1 + phi^2)/(2 (1 - phi^2)) frames (4.76 for phi = 0.9)."""
    import MDAnalysis as mda
    from MDAnalysis.coordinates.memory import MemoryReader
    from scipy import stats as sst
    from scipy.signal import lfilter

    rng = np.random.default_rng(seed)

    def ar1(shape):
        e = rng.standard_normal((frames,) + shape) * np.sqrt(1.0 - phi * phi)
        e[0] = rng.standard_normal(shape)
        return lfilter([1.0], [1.0, -phi], e, axis=0)

    pos = np.zeros((frames, n_atoms, 3), dtype=np.float32)
    pos[:, :, 0] = H * sst.norm.cdf(ar1((n_atoms,)))
    vel = np.zeros_like(pos)
    vel[:, :, :2] = np.sqrt(T) * ar1((n_atoms, 2))
    u = mda.Universe.empty(n_atoms, trajectory=False, velocities=True)
    u.load_new(pos, format=MemoryReader, velocities=vel)
    return u, H


def per_frame_sums(u, H, nbins):
    """The 7 per-frame sums of every bin (count, v_x^2, v_y^2, v_x^4, v_y^4, eps, eps^2),
    shape (frames, 7, nbins), computed here independently of LayerAnalysis."""
    edges = np.linspace(0.0, H, nbins + 1)
    out = []
    for _ in u.trajectory:
        x = u.atoms.positions[:, 0].astype(float)
        v = u.atoms.velocities.astype(float)
        vx2, vy2 = v[:, 0] ** 2, v[:, 1] ** 2
        h = [np.histogram(x, edges, weights=w)[0]
             for w in (None, vx2, vy2, vx2**2, vy2**2, 0.5 * (vx2 + vy2))]
        out.append(h + [h[5] ** 2])
    return np.array(out, dtype=float)


def test_layer_errors_are_the_estimators_jackknife_with_blocks_of_10_tau():
    """LayerAnalysis's error bars are analysis.estimators.blocked_jackknife of the per-frame
    sums, with its default block length: blocks of 10 tau_int (in frames) of those sums, the
    same rule energy_statistics applies to a series (here the frames' total energy)."""
    import math

    from analysis import estimators
    from analysis.vibrated import LayerAnalysis

    u, H = correlated_gas(3000)
    nbins, L = 8, 1.0
    r = LayerAnalysis(u.atoms, H, L, nbins=nbins).run().results
    X = per_frame_sums(u, H, nbins)
    tau = estimators.series_tau(X)
    assert 3.5 < tau < 7.0                       # v^2 of AR(1), phi = 0.9: 4.76 frames
    assert r.tau_int == tau and r.errors_problem is None
    assert r.block_len == math.ceil(10 * tau) == estimators.default_block_len(X)
    assert r.n_blocks == 3000 // r.block_len >= 20

    def n_and_T(c, sx2, sy2, sx4, sy4, se, se2):   # written independently of LayerAnalysis
        return np.array([c / (L * H / nbins), (sx2 + sy2) / (2.0 * c), se * se / (se2 - se * se) / c])

    jk = estimators.blocked_jackknife(n_and_T, *[X[:, k] for k in range(7)])
    assert jk.block_len == r.block_len
    np.testing.assert_allclose(r.n, jk.value[0], rtol=1e-12)
    np.testing.assert_allclose(r.n_err, jk.err[0], rtol=1e-10)
    np.testing.assert_allclose(r.T, jk.value[1], rtol=1e-12)
    np.testing.assert_allclose(r.T_err, jk.err[1], rtol=1e-10)
    np.testing.assert_allclose(r.n_f_over_n_err, 2.0 * jk.err[2], rtol=1e-10)  # (d(d+2)/d^2) = 2
    # the same rule for a series: the frames' total energy through energy_statistics
    E = X[:, 5].sum(axis=1)
    st = estimators.energy_statistics(E, 60, 2)
    D = E - E.mean()
    tau_E = max(estimators.tau_int(E).tau, estimators.series_tau(D * D))
    assert st["block_len"] == math.ceil(10 * tau_E) == estimators.block_length(tau_E, E.size)


def test_too_short_profile_production_has_no_error_bar():
    """A trajectory too short for 20 blocks of 10 tau_int: the profile values are there,
    its error bars are NaN with the reason and the frames needed (never an error bar
    from fewer blocks); a block length given explicitly is used as is."""
    from analysis import estimators
    from analysis.vibrated import LayerAnalysis

    u, H = correlated_gas(400)
    r = LayerAnalysis(u.atoms, H, 1.0, nbins=8).run().results
    assert r.block_len * 20 > 400 and r.n_frames_needed == 20 * r.block_len
    assert "too short for the blocked jackknife" in r.errors_problem
    assert "(frames)" in r.errors_problem
    for k in ("n_err", "T_err", "T_x_err", "kappa_y_err", "n_f_over_n_err"):
        assert np.all(np.isnan(r[k])), k
    X = per_frame_sums(u, H, 8)
    np.testing.assert_allclose(r.T, (X[:, 1] + X[:, 2]).sum(0) / (2 * X[:, 0].sum(0)), rtol=1e-12)
    r5 = LayerAnalysis(u.atoms, H, 1.0, nbins=8, block_len=5).run().results
    assert r5.errors_problem is None and r5.n_blocks == 80 and np.all(r5.T_err > 0)
    jk = estimators.blocked_jackknife(lambda c, sx2, sy2: (sx2 + sy2) / (2 * c),
                                      X[:, 0], X[:, 1], X[:, 2], block_len=5)
    np.testing.assert_allclose(r5.T_err, jk.err, rtol=1e-10)


def test_summary_of_a_too_short_profile_asks_for_more_samples(short_vibrated_run):
    """The vibrated summary does not use error bars the profile does not have: its
    SeriesTooShortError asks (in series samples, what the runner's extension counts) for
    the frames the profile needs; the run's files are given by the caller."""
    from analysis.estimators import SeriesTooShortError
    from analysis.vibrated import summarize_run
    from workflow.rundir import dump_parts

    out, run, derived = short_vibrated_run
    # a series long enough for the energy (synthetic), the run's own 31 frames
    nsample = int(round(derived.sample_dt / derived.dt))
    n = 4000
    rng = np.random.default_rng(1)
    data = np.zeros((n, len(seriesfile.columns(derived.template))))
    data[:, 0] = np.arange(n) * nsample
    data[:, 1] = rng.gamma(run.N, 1.0 / run.N * 80, size=n)
    data[:, 3] = 0.5 * data[:, 1]
    h5 = out / "traj_summary_test.h5md"
    with pytest.raises(SeriesTooShortError, match=r"profiles of \d+ frames") as exc:
        summarize_run(data, run, derived, parts=dump_parts(out), h5md=h5,
                      frames=out / "strips.dat")
    per_frame = round(derived.dump_dt / derived.sample_dt)
    assert exc.value.n_needed % per_frame == 0
    frames_needed = exc.value.n_needed // per_frame
    assert frames_needed > 31 and frames_needed % 20 == 0  # 20 blocks of the frames' rule
    assert h5.exists()   # the H5MD copy of the snapshots is written where the caller said


def test_packing_check_flags_a_cell_beyond_close_packing():
    """A gas that collapses into one cell (as the grid DSMC of N = 3e4 did) gets one warning
    naming the count and Groemer's bound; the uniform gas gets none."""
    import MDAnalysis as mda
    from MDAnalysis.coordinates.memory import MemoryReader

    from analysis.vibrated import LayerAnalysis, packing_check

    rng = np.random.default_rng(3)
    n_atoms, frames, H, L, nbins = 400, 40, 40.0, 40.0, 10   # cells 4 x 4: bound 27
    pos = np.zeros((frames, n_atoms, 3), dtype=np.float32)
    pos[:, :, 0] = rng.uniform(0, H, size=(frames, n_atoms))
    pos[:, :, 1] = rng.uniform(0, L, size=(frames, n_atoms))
    vel = np.zeros_like(pos)
    vel[:, :, :2] = rng.normal(0, 1, size=(frames, n_atoms, 2))

    def check(p):
        u = mda.Universe.empty(n_atoms, trajectory=False, velocities=True)
        u.load_new(p, format=MemoryReader, velocities=vel)
        r = LayerAnalysis(u.atoms, H, L, nbins=nbins).run().results
        return packing_check(r, n_atoms, H, L, 1.0, "run A")

    packing, warnings_ = check(pos)
    assert packing["bound"] == 27 and packing["max_count"] < 27 and warnings_ == []
    collapsed = pos.copy()
    collapsed[frames // 2:, :50, 0] = 38.0 + rng.uniform(0, 1.5, size=(frames - frames // 2, 50))
    collapsed[frames // 2:, :50, 1] = 21.0 + rng.uniform(0, 1.5, size=(frames - frames // 2, 50))
    packing, warnings_ = check(collapsed)
    assert packing["max_count"] >= 50 and packing["frames_beyond"] == 0.5
    assert len(warnings_) == 1
    assert "more than hard disks can fill (27, Groemer's bound)" in warnings_[0]
    # y outside [0, L) is wrapped, and a disk beyond the walls (x < 0: behind a sine wall's
    # rest position) is not counted, as in the profile's histogram
    uniform, _ = check(pos)
    shifted = pos.copy()
    shifted[:, :, 1] += 3 * L
    assert check(shifted)[0]["max_count"] == uniform["max_count"]
    behind = pos.copy()
    behind[:, :40, 0], behind[:, :40, 1] = -0.5, 1.0   # 40 > 27 if counted in cell (0, 0)
    packing_b, warnings_b = check(behind)
    assert packing_b["max_count"] < 27 and warnings_b == []
    # the theory's far wall beyond close packing: a warning whatever the cells hold
    u = mda.Universe.empty(n_atoms, trajectory=False, velocities=True)
    u.load_new(pos, format=MemoryReader, velocities=vel)
    r = LayerAnalysis(u.atoms, H, L, nbins=nbins).run().results
    packing, warnings_ = packing_check(r, n_atoms, H, L, 4.0, "run A")
    assert packing["phi_far_wall_theory"] > 0.907 and len(warnings_) == 1
    assert warnings_[0].startswith("run A: the theory's profile puts the far wall at packing")


def test_scan_exponent_fits_measured_and_theory_slopes():
    """N_f = 3 N^0.4 measured and N_f^th = 2N (N/1000)^-0.3 give beta = 0.4, theory 0.7."""
    from analysis.results import Measurement
    from analysis.scans import ScanRow, scan_exponent

    nan = Measurement(float("nan"), float("nan"), "1")
    rows = [ScanRow(N=N, H=50.0, L=50.0, N_f=Measurement(3 * N**0.4, 0.03 * N**0.4, "1"),
                    N_f_over_Nd=nan, T_E_over_T0=nan, theory_N_f_over_Nd=(N / 1000.0) ** -0.3,
                    theory_T_E_over_T0=0.5, X=1.0, T0=nan) for N in (1000, 3000, 10000)]
    fit = scan_exponent(rows)
    assert fit["beta"] == pytest.approx(0.4, abs=1e-12)
    assert fit["theory_beta"] == pytest.approx(0.7, abs=1e-12)
    assert fit["N"] == [1000, 3000, 10000] and fit["chi2_dof"] < 1e-20


@pytest.mark.filterwarnings("ignore:Guessed all Masses:UserWarning",
                            "ignore:Reader has no dt:UserWarning")
def test_frames_of_lammps_are_the_sums_of_its_snapshots(short_vibrated_run):
    """compute strip/sums (strips.dat) at the steps of the snapshots equals the Python twin
    of its sums (analysis.strips.reduce_particles) on those dump frames, to the dumps'
    9 digits; every frame holds every disk; the paper strip's series columns are the sums of
    that strip at the sampled steps."""
    import MDAnalysis as mda

    from analysis import strips

    out, run, derived = short_vibrated_run
    layout = strips.nominal_layout(run.H, run.L, int(derived.frame_bins),
                                   int(derived.frame_modes))
    every = int(round(derived.dump_dt / derived.dt))
    frames = strips.read_frames(out / "strips.dat", layout, every, derived.last_step)
    assert np.all(frames.count.sum(axis=1) + frames.outside == run.N)
    u = mda.Universe(str(out / "dump.lammpstrj.gz"), topology_format="LAMMPSDUMP",
                     format="LAMMPSDUMP")
    compared = 0
    series = seriesfile.read_rows(out / "series.dat")
    cols = seriesfile.columns(derived.template)
    paper = strips.StripLayout(0.5 * run.H - 0.83, 0.5 * run.H + 0.83, 1, run.L)
    for ts in u.trajectory:
        i = int(np.searchsorted(frames.steps, ts.data["step"]))
        assert frames.steps[i] == ts.data["step"]
        x, y = u.atoms.positions[:, 0].astype(float), u.atoms.positions[:, 1].astype(float)
        v = u.atoms.velocities.astype(float)
        want = strips.reduce_particles(layout, x, y, v[:, 0], v[:, 1])
        got = frames._rows()[i]
        np.testing.assert_allclose(got, want, rtol=2e-6, atol=1e-5 * np.abs(want).max())
        row = series[np.searchsorted(series[:, 0], ts.data["step"])]
        p = strips.reduce_particles(paper, x, y, v[:, 0], v[:, 1])
        assert row[cols.index("strip_count")] == p[6]
        np.testing.assert_allclose(row[[cols.index("strip_vx2"), cols.index("strip_vy2")]],
                                   p[7:9], rtol=1e-6)
        compared += 1
    assert compared >= 2
