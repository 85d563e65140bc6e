"""Is there a transition in <F>(gamma)?  The paper's law held against its alternatives.

Geng & Behringer (Sec. III.B.1, Fig. 16a) read a critical packing fraction gamma_c off the mean
drag force: "close to zero", rising linearly, below gamma_c and growing as F_c + d (gamma -
gamma_c)^beta above it (gamma_c = 0.645, beta = 1.53).  A curve through a handful of points
does not show that the data prefer that law.  :func:`compare_transition` fits it together with
the alternatives the data might prefer (the candidates of :mod:`analysis.candidates`: a line, an
exponential, a jump, the paper's law and an offset power law) and ranks them by an information
criterion.  The paper's "close to zero below gamma_c" is tested by
:func:`analysis.floor.below_floor`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ._validate import samples
from .candidates import _K, _MODELS, ModelFit, _exponential, _jump, _line, _offset_with_ci
from .critical import GammaCFit, gamma_c_fit
from .errors import require

#: Models without a transition (the null hypotheses).
NO_TRANSITION = ("line", "exponential")
#: Models with a transition at gamma_c.
TRANSITION = ("jump", "power_law", "offset_power_law")
#: AICc gap to the runner-up above which a preference is called decisive [-].
DECISIVE_DELTA = 4.0


@dataclass(frozen=True)
class TransitionComparison:
    """Candidate models of <F>(gamma) ranked by AICc, with the verdicts they support.

    Attributes
    ----------
    models : tuple of ModelFit
        Every candidate, best (smallest AICc) first.
    preferred : str
        Name of the model with the smallest AICc.
    runner_up : str
        Name of the second best.
    delta : float
        AICc of the runner-up minus that of the preferred model [-] (>= 0).
    decisive : bool
        ``delta > DECISIVE_DELTA`` (= 4).
    transition_delta : float
        Smallest AICc without a transition minus smallest AICc with one [-]; > 0 favours a
        transition.
    transition : str
        ``"transition"``, ``"no transition"`` (each when ``|transition_delta| > 4``) or
        ``"inconclusive"``.
    bic_preferred : str
        Name of the model with the smallest BIC (a cross-check).
    paper : GammaCFit
        The paper's law as fitted by :func:`analysis.critical.gamma_c_fit`, with the 95 %
        bootstrap intervals of ``gamma_c`` [-] and ``beta`` [-].
    offset_gamma_c_ci, offset_beta_ci : tuple of float
        95 % case-bootstrap intervals of gamma_c [-] and beta [-] of the offset power law,
        same resamples as ``paper`` (NaN when ``n_boot`` = 0).
    n : int
        Number of (gamma, <F>) points [-].
    chi2_dof : float
        chi2 / (n - k) of the preferred model [-]; well above 1 means the given sigma
        understate the scatter and every delta above is overstated.
    criterion : str
        The rule in words, for a report table.
    """

    models: tuple[ModelFit, ...]
    preferred: str
    runner_up: str
    delta: float
    decisive: bool
    transition_delta: float
    transition: str
    bic_preferred: str
    paper: GammaCFit
    offset_gamma_c_ci: tuple[float, float]
    offset_beta_ci: tuple[float, float]
    n: int
    chi2_dof: float
    criterion: str

    def model(self, name: str) -> ModelFit:
        """Return the fit of model ``name``."""
        return next(m for m in self.models if m.name == name)


def compare_transition(
    gamma: ArrayLike, force: ArrayLike, sigma: ArrayLike, *, n_boot: int = 200, seed: int = 0
) -> TransitionComparison:
    """Fit no-transition, jump and power-law models to <F>(gamma) and rank them by AICc.

    Parameters
    ----------
    gamma : (n,) array_like
        Packing fractions [-]; repeated values (replicas passed one by one) are allowed.
        At least 7 points and 6 distinct values.
    force : (n,) array_like
        Mean drag force at each point [N] (a replica mean, or one replica's mean).
    sigma : float or (n,) array_like
        Standard error of each ``force`` [N], > 0.  It must contain the scatter between
        replicas (preparations), not only the noise within one run: for replica means, the
        standard error of the mean over replicas.
    n_boot : int
        Case-bootstrap resamples for the gamma_c and beta intervals (>= 0; 0 skips them).
    seed : int
        Seed of the bootstrap, as in :func:`analysis.critical.gamma_c_fit`.

    Returns
    -------
    TransitionComparison
        The fits best first, the preferred model, whether the preference and the
        transition are decisive, gamma_c and beta with their 95 % intervals.

    Notes
    -----
    The likelihood is Gaussian with the given sigma, so -2 ln L = chi2 + const and

        AICc = chi2 + 2k + 2k(k+1)/(n-k-1),        BIC = chi2 + k ln n.

    AICc is primary.  With the 13 or so packing fractions of a sweep the plain AIC is biased
    towards the five-parameter transition models, and AICc's correction removes that bias; it
    penalises them more than BIC does at n < ~20 (2k + 2k(k+1)/(n-k-1) = 18.6 for k = 5,
    n = 13, against k ln n = 12.8), so a transition claimed by AICc is not an artefact of too
    few points.  BIC is reported as a cross-check (``bic_preferred``); it assumes one of the
    candidates is exactly true, which none need be here.  On the straight lines of the
    tests (13 points, 16 seeds) BIC preferred a transition model in 5 seeds, AICc in 1, and
    never decisively.

    Decisive means the runner-up's AICc is more than 4 above the preferred one: an Akaike
    weight ratio above e^2 = 7.4, the point where Burnham & Anderson (Model Selection and
    Multimodel Inference, 2002, Sec. 2.6) say a model has "considerably less" support.  For
    one extra, useless parameter the chi2 drops by a chi2(1) variable, which exceeds
    4 + 2 = 6 (at least the penalty plus the threshold) with probability at most 1.4 %, so a
    decisive choice of a too-rich nested model is rare.  The same threshold decides
    ``transition``: the best transition model against the best smooth one.  Nested models
    (the offset power law is the paper's law with a flat lower branch) will often be within 4
    of each other; then the transition can be decisive while the choice of its form is not.

    Fits: for fixed nonlinear parameters (gamma_c, beta, b) every model is linear in the
    rest, solved in closed form on a grid (gamma_c: ``GAMMA_C_PER_INTERVAL`` = 16 per gap
    between distinct gamma values leaving >= 2 on each side, as in ``gamma_c_fit``; beta:
    41 log-spaced values in ``BETA_RANGE``), then refined by
    :func:`scipy.optimize.least_squares`.  The jump's fit depends only on which points lie
    below gamma_c, so every split is tried and gamma_c is reported at the middle of its gap.
    The paper's law is :func:`analysis.critical.gamma_c_fit` itself.

    Examples
    --------
    >>> g = np.linspace(0.56, 0.80, 13)
    >>> f = np.where(g < 0.645, 0.002, 0.002 + 0.4 * np.clip(g - 0.645, 0, None) ** 1.5)
    >>> cmp = compare_transition(g, f + 1e-4 * np.sin(40 * g), 1e-4, n_boot=0)
    >>> cmp.transition, cmp.model("line").delta_aicc > 100
    ('transition', True)
    """
    require(
        sigma is not None,
        "sigma (the standard errors of force [N]) is required: the "
        "information criteria weigh residuals by it",
    )
    g, f, s = _inputs(gamma, force, sigma)
    n = g.size
    w = 1.0 / s
    paper = gamma_c_fit(g, f, sigma=s, n_boot=n_boot, seed=seed)
    offset, off_ci = _offset_with_ci(g, f, w, n_boot, seed)
    params = {
        "line": _line(g, f, w),
        "exponential": _exponential(g, f, w),
        "jump": _jump(g, f, w),
        "offset_power_law": offset,
        "power_law": {
            "gamma_c": paper.gamma_c,
            "beta": paper.beta,
            "F_c": paper.F_c,
            "slope": paper.slope,
            "d": paper.d,
        },
    }
    fits = _rank(
        [
            (name, p, _K[name], float(np.sum(((_MODELS[name](p, g) - f) * w) ** 2)))
            for name, p in params.items()
        ],
        n,
    )
    best, second = fits[0], fits[1]
    t_delta = min(m.aicc for m in fits if m.name in NO_TRANSITION) - min(
        m.aicc for m in fits if m.name in TRANSITION
    )
    verdict = (
        "transition"
        if t_delta > DECISIVE_DELTA
        else "no transition"
        if t_delta < -DECISIVE_DELTA
        else "inconclusive"
    )
    criterion = (
        f"smallest AICc preferred; decisive if the runner-up is > {DECISIVE_DELTA:g} "
        "above it; transition if the best transition model beats the best smooth "
        f"one by > {DECISIVE_DELTA:g}"
    )
    return TransitionComparison(
        fits,
        best.name,
        second.name,
        second.delta_aicc,
        second.delta_aicc > DECISIVE_DELTA,
        float(t_delta),
        verdict,
        min(fits, key=lambda m: m.bic).name,
        paper,
        off_ci[0],
        off_ci[1],
        n,
        best.chi2 / max(n - best.k, 1),
        criterion,
    )


def _rank(rows, n):
    aicc = np.array([c + 2 * k + 2 * k * (k + 1) / (n - k - 1) for _, _, k, c in rows])
    delta = aicc - aicc.min()
    weight = np.exp(-delta / 2) / np.exp(-delta / 2).sum()
    fits = [
        ModelFit(name, p, k, c, float(a), float(c + k * np.log(n)), float(dl), float(wt))
        for (name, p, k, c), a, dl, wt in zip(rows, aicc, delta, weight, strict=True)
    ]
    return tuple(sorted(fits, key=lambda m: m.aicc))


def _inputs(gamma, force, sigma, min_points=7):
    g = samples(gamma, "gamma", min_size=min_points)
    f = samples(force, "force", min_size=min_points)
    require(g.size == f.size, f"gamma and force must have equal lengths, got {g.size} and {f.size}")
    if min_points >= 7:
        require(
            np.unique(g).size >= 6,
            f"gamma has {np.unique(g).size} distinct values, the transition models need at least 6",
        )
    if sigma is None:
        return g, f, None
    s = np.broadcast_to(np.asarray(sigma, dtype=float), g.shape).copy()
    require(bool(np.all(np.isfinite(s) & (s > 0))), "sigma must be finite and > 0 [N]")
    return g, f, s
