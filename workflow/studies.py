"""The parameter sets behind the paper's section III figures and numbers.

A *preset* scales the statistics: ``demo`` (a couple of minutes on 2 cores),
``full`` (error <= 2 % on sigma_E^2 for every alpha, N = 100 and 1000; about
half an hour on 2 cores).  The production length grows with the energy
relaxation time, ~ 1/(1 - alpha^2) collisions per particle, so that every alpha
gets the same number of independent samples.
"""
from __future__ import annotations

from .schema import HomogeneousRun, ParameterError

ALPHAS = (0.3, 0.5, 0.7, 0.9, 0.99)
PRESETS = {
    # cpp: production collisions per particle at alpha = 0.5, scaled by (1-0.25)/(1-alpha^2)
    #      (the Gaussian thermostat, whose energy decorrelates ~3x slower, gets 1.5x more);
    # elastic: white-noise runs approaching alpha -> 1 (NOTES correction 5)
    "demo": {"cpp": 20000.0, "sizes": (100,), "alphas": (0.5, 0.9), "xi2_factors": (1.0, 4.0),
             "elastic": {}},
    "full": {"cpp": 40000.0, "sizes": (100, 1000), "alphas": ALPHAS, "xi2_factors": (0.25, 1.0, 4.0),
             "elastic": {"cpp": 10000.0, "sizes": (100, 300), "alphas": (0.995, 0.999)}},
}
GAUSSIAN_FACTOR = 1.5


def _scaled(cpp_half: float, alpha: float) -> tuple[float, float]:
    """(production collisions per particle, sample interval) for restitution alpha."""
    relax = (1 - 0.5**2) / (1 - alpha**2)
    return cpp_half * relax, max(0.5, 0.1 / (1 - alpha**2))


def section3_runs(preset: str = "demo", seed: int = 1) -> list[HomogeneousRun]:
    """DSMC runs of paper sec. III: sigma_E^2(alpha) for both thermostats and several N,
    plus alpha = 0.5 at several noise strengths (Figs. allrescaled, allrescalebis)."""
    if preset not in PRESETS:
        raise ParameterError(f"preset={preset!r} is invalid: valid are {sorted(PRESETS)}")
    p = PRESETS[preset]
    runs = []
    for thermostat in ("stochastic", "gaussian"):
        for N in p["sizes"]:
            for alpha in p["alphas"]:
                cpp, every = _scaled(p["cpp"] * (GAUSSIAN_FACTOR if thermostat == "gaussian" else 1),
                                     alpha)
                runs.append(HomogeneousRun(method="dsmc", N=N, alpha=alpha, thermostat=thermostat,
                                           seed=seed, collisions_per_particle=cpp,
                                           sample_every=every))
    # noise strengths at alpha = 0.5: xi2 = factor * (the value giving T = 1)
    from .runner import thermostat_parameter

    for N in p["sizes"]:
        cpp, every = _scaled(p["cpp"], 0.5)
        for f in p["xi2_factors"]:
            if f == 1.0:
                continue  # the default-xi2 run above
            base = HomogeneousRun(method="dsmc", N=N, alpha=0.5, thermostat="stochastic",
                                  seed=seed, collisions_per_particle=cpp, sample_every=every)
            runs.append(HomogeneousRun(method="dsmc", N=N, alpha=0.5, thermostat="stochastic",
                                       xi2=f * thermostat_parameter(base), seed=seed,
                                       collisions_per_particle=cpp, sample_every=every))
    el = p["elastic"]
    for N in el.get("sizes", ()):
        for alpha in el["alphas"]:
            cpp, every = _scaled(el["cpp"], alpha)
            runs.append(HomogeneousRun(method="dsmc", N=N, alpha=alpha, thermostat="stochastic",
                                       seed=seed, collisions_per_particle=cpp, sample_every=every))
    return runs
