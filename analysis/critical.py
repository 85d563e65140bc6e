"""The critical packing fraction gamma_c: the paper's law of <F>(gamma), and r measured from it.

Geng & Behringer fit the mean force <F> against the packing fraction gamma by a line below a
critical gamma_c joined to F_c + d (gamma - gamma_c)^beta above it (Fig. 16a, beta = 1.53,
gamma_c = 0.645), and plot forces against the reduced packing fraction
r = (gamma - gamma_c)/gamma_c (Figs. 16b, 20).  This module holds that fit
(:func:`gamma_c_fit`, with bootstrap intervals), the grid of gamma_c and beta candidates
transition fits search (:func:`gamma_c_grid`) and :func:`reduced_packing`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import least_squares

from ._validate import paired, positive
from .errors import require

#: Bounds of the exponent beta searched by :func:`gamma_c_fit` [-].
BETA_RANGE = (0.1, 10.0)
#: Candidate gamma_c values tried inside each interval between neighbouring data points.
GAMMA_C_PER_INTERVAL = 16


@dataclass(frozen=True)
class GammaCFit:
    """Piecewise law of the mean force against the packing fraction (paper Fig. 16a).

    Attributes
    ----------
    gamma_c : float
        Critical packing fraction [-].
    beta : float
        Exponent of the power-law branch [-].
    d : float
        Amplitude of the power-law branch [N].
    slope : float
        dF/dgamma of the linear branch [N].
    intercept : float
        F at gamma = 0 of the linear branch [N].
    F_c : float
        slope * gamma_c + intercept, the force at gamma_c [N].
    gamma_c_ci : tuple of float
        95 % case-bootstrap percentile interval of ``gamma_c`` [-] (NaN if ``n_boot`` = 0).
    beta_ci : tuple of float
        Same for ``beta`` [-].
    residual_rms : float
        Root mean square of the (unweighted) residuals [N].
    n_boot : int
        Number of bootstrap resamples that could be fitted [-].
    """

    gamma_c: float
    beta: float
    d: float
    slope: float
    intercept: float
    F_c: float
    gamma_c_ci: tuple[float, float]
    beta_ci: tuple[float, float]
    residual_rms: float
    n_boot: int


#: Fewest bootstrap resamples for a 95 % interval that ``dragcell gamma-c`` accepts: its 2.5
#: and 97.5 percentiles then each have a resample beyond them (fewer give a meaningless CI).
MIN_BOOT = 40


def reduced_packing(gamma: ArrayLike, gamma_c: float) -> float | np.ndarray:
    """Reduced packing fraction r = (gamma - gamma_c) / gamma_c.

    Parameters
    ----------
    gamma : float or array_like
        Packing fraction(s) [-].
    gamma_c : float
        Critical packing fraction [-], > 0.

    Returns
    -------
    float or ndarray
        r [-], of the shape of ``gamma``.

    Examples
    --------
    >>> round(reduced_packing(0.754, 0.645), 4)
    0.169
    """
    gamma_c = positive(gamma_c, "gamma_c")
    r = (np.asarray(gamma, dtype=float) - gamma_c) / gamma_c
    return float(r) if r.ndim == 0 else r


def gamma_c_fit(
    gamma: ArrayLike,
    force: ArrayLike,
    *,
    sigma: ArrayLike | None = None,
    n_boot: int = 200,
    seed: int = 0,
) -> GammaCFit:
    """Fit the paper's linear-then-power-law law of <F>(gamma) and locate gamma_c.

    Parameters
    ----------
    gamma : (n,) array_like
        Packing fractions [-], at least 6 distinct values.
    force : (n,) array_like
        Mean drag force at each packing fraction [N].
    sigma : float or (n,) array_like, optional
        Standard errors of ``force`` [N], > 0, used as weights 1/sigma.
    n_boot : int
        Case-bootstrap resamples for the confidence intervals (>= 0; 0 skips them).
    seed : int
        Seed of the bootstrap's :func:`numpy.random.default_rng`; the result is
        deterministic for a given seed.

    Returns
    -------
    GammaCFit
        Best-fit parameters, 95 % bootstrap intervals of gamma_c and beta, residual rms.

    Notes
    -----
    The model, continuous at gamma_c (paper Sec. III.B.1)::

        F = slope * gamma + intercept                       gamma <  gamma_c
        F = F_c + d * (gamma - gamma_c) ** beta             gamma >= gamma_c,
        F_c = slope * gamma_c + intercept

    For fixed (gamma_c, beta) it is linear in (F_c, slope, d), so the global search solves
    that weighted linear least-squares problem on a grid: ``GAMMA_C_PER_INTERVAL`` = 16
    candidates inside each gap between sorted distinct gamma values that leave at least 2
    of them on each side, times 41 log-spaced beta in ``BETA_RANGE`` = (0.1, 10).  The best
    grid point starts a bounded :func:`scipy.optimize.least_squares` refinement of all five
    parameters.  The intervals are the 2.5 and 97.5 percentiles over ``n_boot`` refits of
    (gamma, F) pairs drawn with replacement; resamples with fewer than 6 distinct gamma
    values are skipped (``n_boot`` in the result counts the rest).

    Examples
    --------
    >>> g = np.linspace(0.55, 0.80, 26)
    >>> f = np.where(g < 0.645, 0.2 * g - 0.05, 0.2 * 0.645 - 0.05
    ...              + 40 * np.clip(g - 0.645, 0, None) ** 1.53)
    >>> fit = gamma_c_fit(g, f, n_boot=0)
    >>> round(fit.gamma_c, 4), round(fit.beta, 3)
    (0.645, 1.53)
    """
    g, f, sigma = paired(gamma, force, sigma, names=("gamma", "force"))
    require(
        np.unique(g).size >= 6,
        f"gamma has {np.unique(g).size} distinct values, the "
        "five-parameter gamma_c fit needs at least 6",
    )
    require(
        isinstance(n_boot, (int, np.integer)) and n_boot >= 0,
        f"n_boot = {n_boot!r} must be an integer >= 0",
    )
    w = np.ones_like(f) if sigma is None else 1.0 / sigma
    best = _gamma_c_single(g, f, w)
    rng = np.random.default_rng(seed)
    boot = []
    for _ in range(n_boot):  # few points, so a Python loop over resamples is cheap
        idx = rng.integers(0, g.size, g.size)
        if np.unique(g[idx]).size >= 6:
            boot.append(_gamma_c_single(g[idx], f[idx], w[idx])[:2])
    boot = np.array(boot).reshape(-1, 2)
    ci = np.percentile(boot, [2.5, 97.5], axis=0) if boot.size else np.full((2, 2), np.nan)
    gc, beta, f_c, slope, d = best
    rms = float(np.sqrt(np.mean((_piecewise(best, g) - f) ** 2)))
    return GammaCFit(
        float(gc),
        float(beta),
        float(d),
        float(slope),
        float(f_c - slope * gc),
        float(f_c),
        (float(ci[0, 0]), float(ci[1, 0])),
        (float(ci[0, 1]), float(ci[1, 1])),
        rms,
        len(boot),
    )


def gamma_c_grid(gamma: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return the distinct gamma, and the gamma_c and beta candidates a transition fit searches.

    gamma_c: ``GAMMA_C_PER_INTERVAL`` points inside each gap between sorted distinct gamma
    values that leaves at least 2 of them on each side; beta: 41 log-spaced values in
    ``BETA_RANGE`` [-].
    """
    u = np.unique(gamma)
    frac = (np.arange(GAMMA_C_PER_INTERVAL) + 0.5) / GAMMA_C_PER_INTERVAL
    gcs = (u[1:-2, None] + np.diff(u)[1:-1, None] * frac).ravel()
    return u, gcs, np.geomspace(*BETA_RANGE, 41)


def _gamma_c_single(g, f, w) -> np.ndarray:
    """Grid search plus refinement; returns (gamma_c, beta, F_c, slope, d)."""
    u, gcs, betas = gamma_c_grid(g)
    w2 = w * w
    below = np.minimum(g - gcs[:, None], 0)  # (C, n)
    above = np.maximum(g - gcs[:, None], 0)[:, None, :] ** betas[:, None]  # (C, B, n)
    # Normal equations of the basis (1, below, above) from sums, cheaper than the design.
    aw = above * w2
    s_b, s_bb, s_bf = below @ w2, (below * below) @ w2, (below * f) @ w2
    s_a, s_ab, s_aa = aw.sum(-1), np.einsum("cbn,cn->cb", aw, below), (aw * above).sum(-1)
    one = np.ones_like(s_a)
    s_b, s_bb = s_b[:, None] * one, s_bb[:, None] * one
    normal = np.stack(
        [
            np.stack([w2.sum() * one, s_b, s_a], -1),
            np.stack([s_b, s_bb, s_ab], -1),
            np.stack([s_a, s_ab, s_aa], -1),
        ],
        -2,
    )  # (C, B, 3, 3)
    rhs = np.stack([(f @ w2) * one, s_bf[:, None] * one, aw @ f], -1)  # (C, B, 3)
    coef = np.linalg.solve(normal, rhs[..., None])[..., 0]
    rss = (f * f) @ w2 - np.sum(coef * rhs, axis=-1)
    i, j = np.unravel_index(np.argmin(rss), rss.shape)
    start = np.array([gcs[i], betas[j], *coef[i, j]])
    lower = [u[1], BETA_RANGE[0], -np.inf, -np.inf, -np.inf]
    upper = [u[-2], BETA_RANGE[1], np.inf, np.inf, np.inf]
    res = least_squares(
        lambda p: (_piecewise(p, g) - f) * w, start, bounds=(lower, upper), x_scale="jac"
    )
    return res.x


def _piecewise(p, g):
    gc, beta, f_c, slope, d = p
    return f_c + slope * np.minimum(g - gc, 0) + d * np.maximum(g - gc, 0) ** beta
