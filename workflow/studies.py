"""The parameter sets behind the paper's section III figures and numbers.

A *statistics level* (:data:`STATISTICS`, ``granfluct study section3 --statistics``)
scales the runs: ``demo`` (a couple of minutes on 2 cores), ``full`` (error <= 2 % on
sigma_E^2 for every alpha, N = 100 and 1000; about half an hour on 2 cores); it is not a
preset of ``granfluct reproduce`` (a TOML file, :mod:`workflow.preset`).  The production
length grows with the energy relaxation time, ~ 1/(1 - alpha^2) mean free times,
so that every alpha gets the same number of independent samples.
"""
from __future__ import annotations

from .schema import EDMD_THERMOSTATS, HomogeneousParameters, ParameterError, VibratedParameters, check_choice

ALPHAS = (0.3, 0.5, 0.7, 0.9, 0.99)
STATISTICS = {
    # production: production, mean free times, at alpha = 0.5, scaled by (1-0.25)/(1-alpha^2)
    #      (the Gaussian thermostat, whose energy decorrelates ~3x slower, gets 1.5x more);
    # elastic: white-noise runs approaching alpha -> 1 (correction C5, docs/theory.md §C5)
    "demo": {"production": 20000.0, "sizes": (100,), "alphas": (0.5, 0.9), "xi2_factors": (1.0, 4.0),
             "elastic": {}},
    "full": {"production": 40000.0, "sizes": (100, 1000), "alphas": ALPHAS, "xi2_factors": (0.25, 1.0, 4.0),
             "elastic": {"production": 10000.0, "sizes": (100, 300), "alphas": (0.995, 0.999)}},
}
GAUSSIAN_FACTOR = 1.5


def _scaled(production_half: float, alpha: float) -> tuple[float, float]:
    """(production, mean free times,, sample interval) for restitution alpha."""
    relax = (1 - 0.5**2) / (1 - alpha**2)
    return production_half * relax, max(0.5, 0.1 / (1 - alpha**2))


#: the methods of study section3: DSMC, or the event-driven MD (its thermostats only)
SECTION3_METHODS = ("dsmc", "edmd-homogeneous")


def section3_runs(statistics="demo", seed: int = 1, method: str = "dsmc") -> list[HomogeneousParameters]:
    """Runs of paper sec. III: sigma_E^2(alpha) for both thermostats and several N,
    plus alpha = 0.5 at several noise strengths (Figs. allrescaled, allrescalebis).

    statistics : a name of :data:`STATISTICS`, or a mapping with the same keys
        ("production", "sizes", "alphas", "xi2_factors", "elastic":
        {"production", "sizes", "alphas"} or {}; a preset's [homogeneous]).
    method : "dsmc", or "edmd-homogeneous" (only the runs of the thermostats of
        schema.EDMD_THERMOSTATS: the white-noise runs need the stochastic one).
    """
    if isinstance(statistics, str):
        p = STATISTICS[check_choice("statistics", statistics, tuple(sorted(STATISTICS)))]
    else:
        p = statistics
    check_choice("method", method, SECTION3_METHODS)
    runs = _section3_dsmc_runs(p, seed)
    if method == "dsmc":
        return runs
    return [HomogeneousParameters.from_mapping(dict(r.as_dict(), method=method)) for r in runs
            if r.thermostat in EDMD_THERMOSTATS]


def _section3_dsmc_runs(p: dict, seed: int) -> list[HomogeneousParameters]:
    runs = []
    for thermostat in ("stochastic", "gaussian"):
        for N in p["sizes"]:
            for alpha in p["alphas"]:
                production, every = _scaled(p["production"] * (GAUSSIAN_FACTOR if thermostat == "gaussian" else 1),
                                     alpha)
                runs.append(HomogeneousParameters(method="dsmc", N=N, alpha=alpha, thermostat=thermostat,
                                                  seed=seed, production=production,
                                                  sample_every=every))
    # noise strengths at alpha = 0.5: xi2 = factor * (the value giving T = 1)
    from .plan import thermostat_parameter

    for N in p["sizes"]:
        production, every = _scaled(p["production"], 0.5)
        for f in p["xi2_factors"]:
            if f == 1.0:
                continue  # the default-xi2 run above
            base = HomogeneousParameters(method="dsmc", N=N, alpha=0.5, thermostat="stochastic",
                                         seed=seed, production=production, sample_every=every)
            runs.append(HomogeneousParameters(method="dsmc", N=N, alpha=0.5, thermostat="stochastic",
                                              xi2=f * thermostat_parameter(base), seed=seed,
                                              production=production, sample_every=every))
    el = p["elastic"]
    for N in el.get("sizes", ()):
        for alpha in el["alphas"]:
            production, every = _scaled(el["production"], alpha)
            runs.append(HomogeneousParameters(method="dsmc", N=N, alpha=alpha, thermostat="stochastic",
                                              seed=seed, production=production, sample_every=every))
    return runs


# ---------------------------------------------------------------------------
# the white-noise kick interval of the event-driven MD

#: energy injected per kick, fractions of the kinetic energy, of the study (the default
#: of the runs is plan.KICK_HEATING = 0.01)
KICK_HEATINGS = (0.003, 0.01, 0.03, 0.1)


def kick_interval_runs(N: int = 100, alphas=(0.3, 0.5, 0.9, 0.99), heatings=KICK_HEATINGS,
                       production: float = 10000.0, seed: int = 1) -> list:
    """White noise by EDMD at several kick intervals tau_k, each the interval in which the
    noise injects a fraction ``heating`` of the kinetic energy (plan.heating_interval),
    and the DSMC's exact white noise beside each alpha; each run production
    long at alpha = 0.5, scaled by the energy's relaxation time as section III's runs:
    how sigma_E^2 and a2 depend on tau_k (`granfluct study kick-interval` prints the table,
    docs/validation/edmd.md; the default interval, plan.kick_interval, comes from it)."""
    from .plan import heating_interval

    runs = []
    for alpha in alphas:
        production, every = _scaled(production, alpha)
        common = dict(N=N, alpha=alpha, thermostat="stochastic", seed=seed,
                      production=production, sample_every=every)
        runs.append(HomogeneousParameters(method="dsmc", **common))
        base = HomogeneousParameters(method="edmd-homogeneous", **common)
        for h in heatings:
            runs.append(HomogeneousParameters(method="edmd-homogeneous",
                                              kick_interval=heating_interval(base, h), **common))
    return runs


# ---------------------------------------------------------------------------
# section II: size scans of the vibrated gas at fixed density

SCANS = ("square", "L", "H")


def section2_size_scan(kind: str = "square", sizes=(100, 300, 1000, 3000), density: float = 0.04,
                       alpha: float = 0.99, base_side: float = 50.0, seed: int = 1,
                       method: str = "dsmc-vibrated", relax_factor: float = 150.0,
                       production_floor: float = 4000.0, **run_options):
    """Runs of the vibrated gas (thermal wall, T0 = 1) at fixed density for N_f(N), T_E(N).

    kind : "square" (H = L = sqrt(N/density)), "L" (H = base_side fixed, L grows) or
        "H" (L = base_side fixed, H grows).
    The production length is relax_factor times the heat-diffusion time across H,
    (H/lambda)^2 mean free times (at least production_floor), so that every size gets
    a comparable number of independent samples; dumps ~1000 frames per run (300 for MD).
    run_options : further VibratedParameters parameters (e.g. overlap, np for MD).
    """
    check_choice("scan", kind, SCANS)

    runs = []
    lam = 1.0 / (2.0 * 2.0**0.5 * density)
    for N in sizes:
        H = {"square": (N / density) ** 0.5, "L": base_side, "H": N / (density * base_side)}[kind]
        production = max(production_floor, relax_factor * (H / lam) ** 2)
        try:
            runs.append(VibratedParameters(method=method, N=int(N), H=float(H), density=density,
                                           alpha=alpha, wall="thermal", T0=1.0, seed=seed,
                                           production=production, sample_every=max(0.5, production / 40000),
                                           dump_every=production / (300 if method == "md-vibrated" else 1000),
                                           **run_options))
        except ParameterError as exc:
            raise ParameterError(f"the {kind} scan's run N={N} (H={H:g}, production "
                                 f"max({production_floor:g}, {relax_factor:g} (H/lambda)^2) = {production:.4g} "
                                 f"mean free times): {exc}") from None
    return runs
