"""The candidate laws of <F>(gamma) that :func:`analysis.transition.compare_transition` ranks.

Each is a law of the mean drag force against the packing fraction gamma with k fitted
parameters, fitted by weighted least squares (the linear parameters in closed form on a grid of
the nonlinear ones, then refined), and its fit is a :class:`ModelFit`:

- ``"line"`` (k = 2): F = c0 + c1 gamma -- no transition;
- ``"exponential"`` (k = 3): F = c + A exp(b (gamma - gamma_mid)) -- smooth monotone growth, no
  transition (the line is its b -> 0 limit);
- ``"jump"`` (k = 5): a line below gamma_c, another line above it, a step between;
- ``"power_law"`` (k = 5): the paper's law, linear below, F_c + d (gamma - gamma_c)^beta above
  (:func:`analysis.critical.gamma_c_fit`);
- ``"offset_power_law"`` (k = 4): F0 below, F0 + d (gamma - gamma_c)^beta above.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import least_squares

from .critical import BETA_RANGE, gamma_c_grid

#: Grid of b * (gamma range) searched by the exponential fit [-].
EXP_RATE_GRID = np.concatenate([-np.geomspace(40.0, 0.05, 60), np.geomspace(0.05, 40.0, 60)])


@dataclass(frozen=True)
class ModelFit:
    """One candidate model of <F>(gamma), fitted by weighted least squares.

    Attributes
    ----------
    name : str
        Model name (module docstring table).
    params : dict of str to float
        Best-fit parameters: forces and amplitudes [N], ``gamma_c`` [-], ``beta`` [-], the
        exponential's ``b`` [-] (per unit packing fraction), slopes dF/dgamma [N].
    k : int
        Number of fitted parameters [-] (``gamma_c`` counts as one).
    chi2 : float
        Weighted residual sum of squares, sum ((F_model - F) / sigma)^2 [-].
    aicc : float
        Small-sample Akaike criterion chi2 + 2k + 2k(k+1)/(n-k-1) [-].
    bic : float
        Bayesian criterion chi2 + k ln n [-].
    delta_aicc : float
        ``aicc`` minus the smallest ``aicc`` of the comparison [-].
    weight : float
        Akaike weight exp(-delta_aicc/2) / sum over models [-].
    """

    name: str
    params: dict
    k: int
    chi2: float
    aicc: float
    bic: float
    delta_aicc: float
    weight: float

    def predict(self, gamma: ArrayLike) -> np.ndarray:
        """Return the model's <F> [N] at packing fractions ``gamma`` [-]."""
        return _MODELS[self.name](self.params, np.asarray(gamma, dtype=float))


# --- models -----------------------------------------------------------------------------


def _p_line(p, g):
    return p["c0"] + p["c1"] * g


def _p_exp(p, g):
    return p["c"] + p["A"] * np.exp(p["b"] * (g - p["gamma_mid"]))


def _p_jump(p, g):
    lo = p["below_F"] + p["below_slope"] * (g - p["gamma_c"])
    hi = p["above_F"] + p["above_slope"] * (g - p["gamma_c"])
    return np.where(g < p["gamma_c"], lo, hi)


def _p_paper(p, g):
    x = g - p["gamma_c"]
    return p["F_c"] + p["slope"] * np.minimum(x, 0) + p["d"] * np.maximum(x, 0) ** p["beta"]


def _p_offset(p, g):
    return p["F0"] + p["d"] * np.maximum(g - p["gamma_c"], 0) ** p["beta"]


_MODELS = {
    "line": _p_line,
    "exponential": _p_exp,
    "jump": _p_jump,
    "power_law": _p_paper,
    "offset_power_law": _p_offset,
}
_K = {"line": 2, "exponential": 3, "jump": 5, "power_law": 5, "offset_power_law": 4}


# --- fits ---------------------------------------------------------------------------------


def _two(h, f, w2):
    """Weighted least squares of f on (1, h), vectorised over h's leading axes."""
    s0, s1, s11 = w2.sum(), h @ w2, (h * h) @ w2
    t0, t1 = f @ w2, (h * f) @ w2
    det = s0 * s11 - s1 * s1
    with np.errstate(divide="ignore", invalid="ignore"):
        c1 = (s0 * t1 - s1 * t0) / det
        c0 = (t0 - c1 * s1) / s0
        rss = (f * f) @ w2 - c0 * t0 - c1 * t1
    bad = ~np.isfinite(rss) | (np.abs(det) <= 1e-12 * np.abs(s0 * s11))
    return c0, c1, np.where(bad, np.inf, rss)


def _line(g, f, w):
    c0, c1, _ = _two(g, f, w * w)
    return {"c0": float(c0), "c1": float(c1)}


def _exponential(g, f, w):
    mid, span = 0.5 * (g.min() + g.max()), np.ptp(g)
    b = EXP_RATE_GRID / span
    c0, c1, rss = _two(np.exp(b[:, None] * (g - mid)), f, w * w)
    i = int(np.argmin(rss))
    res = least_squares(
        lambda p: (p[0] + p[1] * np.exp(p[2] * (g - mid)) - f) * w,
        [c0[i], c1[i], b[i]],
        x_scale="jac",
        bounds=([-np.inf, -np.inf, b.min()], [np.inf, np.inf, b.max()]),
    )
    return {
        "c": float(res.x[0]),
        "A": float(res.x[1]),
        "b": float(res.x[2]),
        "gamma_mid": float(mid),
    }


def _jump(g, f, w):
    u = np.unique(g)
    best = (np.inf, None)
    for j in range(2, u.size - 1):  # >= 2 distinct values on each side: a line each
        lo = g < u[j]
        a0, a1, r_lo = _two(g[lo], f[lo], w[lo] ** 2)
        b0, b1, r_hi = _two(g[~lo], f[~lo], w[~lo] ** 2)
        if r_lo + r_hi < best[0]:
            gc = 0.5 * (u[j - 1] + u[j])
            best = (
                r_lo + r_hi,
                {
                    "gamma_c": float(gc),
                    "below_F": float(a0 + a1 * gc),
                    "below_slope": float(a1),
                    "above_F": float(b0 + b1 * gc),
                    "above_slope": float(b1),
                },
            )
    return best[1]


def _offset_single(g, f, w):
    """Grid plus refinement of F0 + d max(g - gc, 0)^beta; returns (gc, beta, F0, d)."""
    u, gcs, betas = gamma_c_grid(g)
    h = np.maximum(g - gcs[:, None], 0)[:, None, :] ** betas[:, None]  # (C, B, n)
    c0, c1, rss = _two(h, f, w * w)
    i, j = np.unravel_index(np.argmin(rss), rss.shape)
    start = [gcs[i], betas[j], c0[i, j], c1[i, j]]
    res = least_squares(
        lambda p: (p[2] + p[3] * np.maximum(g - p[0], 0) ** p[1] - f) * w,
        start,
        bounds=([u[1], BETA_RANGE[0], -np.inf, -np.inf], [u[-2], BETA_RANGE[1], np.inf, np.inf]),
        x_scale="jac",
    )
    return res.x


def _offset_with_ci(g, f, w, n_boot, seed):
    gc, beta, f0, d = _offset_single(g, f, w)
    rng = np.random.default_rng(seed)  # the same resamples as gamma_c_fit's bootstrap
    boot = []
    for _ in range(n_boot):
        idx = rng.integers(0, g.size, g.size)
        if np.unique(g[idx]).size >= 6:
            boot.append(_offset_single(g[idx], f[idx], w[idx])[:2])
    boot = np.array(boot).reshape(-1, 2)
    ci = np.percentile(boot, [2.5, 97.5], axis=0) if boot.size else np.full((2, 2), np.nan)
    params = {"gamma_c": float(gc), "beta": float(beta), "F0": float(f0), "d": float(d)}
    return params, ((float(ci[0, 0]), float(ci[1, 0])), (float(ci[0, 1]), float(ci[1, 1])))
