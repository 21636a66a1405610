"""The corrections this project makes to the printed paper: the one list.

Visco et al., EPJ B 51, 377 (2006) prints some formulas that the project corrects. Each
correction is derived and explained in ``docs/theory.md`` §C (one heading per id, with the
same title); this module holds the list that the report shows (``analysis.report``) and
that every other mention cites by id, e.g. "correction C3, docs/theory.md §C3"
(:func:`cite`).  ``tests/test_corrections.py`` checks that the ids and titles here, the
headings of docs/theory.md §C and the report's table agree.

The numbers in ``consequence`` are computed from :mod:`analysis.theory`, so that they are
the numbers the code uses.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

from . import theory

THEORY_DOC = "docs/theory.md"


@dataclass(frozen=True)
class Correction:
    """One correction of the printed paper.

    id : "C1", "C2", ...; the anchor of its section in docs/theory.md.
    title : the heading of that section (after "§<id> ").
    paper : where the paper prints it (equation label or section).
    printed, corrected : the printed and the corrected forms (plain text).
    consequence : what it changes numerically.
    code : where the project implements it.
    """

    id: str
    title: str
    paper: str
    printed: str
    corrected: str
    consequence: str
    code: str

    @property
    def section(self) -> str:
        """Where it is derived: "docs/theory.md §C3"."""
        return f"{THEORY_DOC} §{self.id}"

    def as_dict(self) -> dict:
        """For report.json: the fields and the section."""
        return dict(asdict(self), section=self.section)


def _corrections() -> tuple[Correction, ...]:
    brey, brey_printed = theory.sigma_E2_brey(0.5, 2), theory.sigma_E2_brey(0.5, 2, variant="printed")
    a2, a2_printed = theory.a2_gaussian(0.5, 2), theory.a2_gaussian(0.5, 2, variant="printed")
    brey3 = theory.sigma_E2_brey(0.5, 3)
    brey3_printed = theory.sigma_E2_brey(0.5, 3, normalisation="printed")
    empty = theory.strip_empty_probability(1.0)
    elastic, elastic_100 = (theory.sigma_E2_stochastic_elastic_limit(2),
                            theory.sigma_E2_stochastic_elastic_limit(2, 100))
    return (
        Correction(
            "C1", "Cumulants of the total energy carry (p-1)!", "eq. (energymom)",
            "<E^p>_c = (N d/(2 l_m)) int T^p dl",
            "<E^p>_c = (p-1)! (N d/(2 l_m)) int T^p dl",
            "none for p = 1, 2 (N_f, T_E, T_g unchanged); the third cumulant is twice the "
            "printed one, the fourth six times.",
            "analysis.theory.cumulant_energy"),
        Correction(
            "C2", "The Fokker-Planck term of the white noise is a Laplacian", "eq. (boltz)",
            "(xi0^2/2) (d/dv1) f, a single derivative",
            "(xi0^2/2) nabla_v1^2 f",
            "none numerically: the thermostats realise Wiener increments (heating rate "
            "d xi0^2/2 per particle, checked by a test).",
            "fix thermostat/stochastic, fix dsmc"),
        Correction(
            "C3", "The empty strip has weight e^{-n dx}", "eq. (pdfstripe2)",
            "point mass 2 e^{-n dx} delta(eps)",
            "point mass e^{-n dx} delta(eps), the probability of an empty strip",
            f"the pdf integrates to 1; the predicted empty-strip fraction is halved "
            f"({empty:.3f} instead of {2 * empty:.3f} at <N> = 1); the table compares the "
            "measured fraction with both.",
            "analysis.theory.strip_empty_probability"),
        Correction(
            "C4", "Numerator of a2 for the Gaussian thermostat: (1-alpha), not (1-alpha^2)",
            "eq. (a2gauss)",
            "numerator 16(1-alpha^2)(1-2alpha^2)",
            "numerator 16(1-alpha)(1-2alpha^2)",
            f"a2 at d = 2, alpha = 0.5: {a2:.4f} instead of {a2_printed:.4f}; Brey's sigma_E^2 "
            f"(eq. sigmaegauss): {brey:.4f} instead of {brey_printed:.4f}; the DSMC rows of the "
            "table say which one holds.",
            "analysis.theory.a2_gaussian"),
        Correction(
            "C5", "The elastic limit of the white-noise gas is 4/(3d), not d/sqrt 2",
            "sec. IV (Conclusion)",
            "white noise: sigma_E^2 -> ~ d/sqrt(2) as alpha -> 1",
            "sigma_E^2 -> 4/(3d) (2/3 in 2D), with the finite-N generalised-gamma form",
            f"2D: {elastic:.3f} instead of {2 / 2 ** 0.5:.3f} ({elastic_100:.3f} at N = 100); "
            "measured rows in the table.",
            "analysis.theory.sigma_E2_stochastic_elastic_limit"),
        Correction(
            "C6", "Notation slips", "eq. (boltzpos), local Maxwellian (sec. II.A), sec. III.A",
            "eq. (boltzpos) mixes v and v1; the local Maxwellian is written for one Cartesian "
            "component; the noise strength is called Gamma in sec. III.A",
            "one velocity variable; the d-dimensional local Maxwellian; Gamma read as xi0^2",
            "none numerically.",
            "none"),
        Correction(
            "C7", "Brey's formula is Var(E)/(N T^2): sigma_E^2 is (2/d)^2 times it",
            "eq. (sigmaegauss) in d = 3 (found by this project)",
            "sigma_E^2 = d(d+1)/2 + d(d+2)/4 a2 + d^2 b",
            "sigma_E^2 = (2/d)^2 [d(d+1)/2 + d(d+2)/4 a2 + d^2 b]",
            f"d = 3, alpha = 0.5: sigma_E^2 = {brey3:.4f}, not {brey3_printed:.4f}; "
            "identical in 2D.",
            "analysis.theory.sigma_E2_brey (normalisation)"),
        Correction(
            "C8", "The effective density n_f(x) lacks a 1/dx",
            "sec. II.C, after eq. (localcumulant) (found by this project)",
            "n_f(x) = (d(d+2)/d^2) <eps>^2/<eps^2>_c, = n(x) without correlations",
            "n_f(x) dx = (d(d+2)/d^2) <eps>^2/<eps^2>_c, = n(x) dx, the mean number in the strip",
            "none on Fig. effectivedensity, a ratio: the measured combination is divided by "
            "the mean occupation <N> of each strip.",
            "analysis.vibrated.LayerAnalysis (n_f_over_n)"),
    )


CORRECTIONS: tuple[Correction, ...] = _corrections()
_BY_ID = {c.id: c for c in CORRECTIONS}


def get(cid: str) -> Correction:
    """The correction with id ``cid`` ("C3"); KeyError naming the known ids otherwise."""
    try:
        return _BY_ID[cid]
    except KeyError:
        raise KeyError(f"{cid!r} is not a correction id: known are {', '.join(_BY_ID)}") from None


def cite(cid: str) -> str:
    """How text cites a correction: "correction C3, docs/theory.md §C3"."""
    return f"correction {get(cid).id}, {get(cid).section}"
