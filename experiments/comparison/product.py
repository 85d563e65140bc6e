"""The paper's product form of the mean drag, F = f1(a) f2(omega) f3(r), fitted to the DEM.

:func:`fit_product` fits ``F = K (a / a_ref)^p (1 + b log10(omega / omega_ref)) (1 + d r^beta)``
by least squares on ln F to every finished point above gamma_c, fitting only the factors whose
axis the sweeps vary; :class:`ProductFit` holds the parameters, their errors and the points.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from analysis import critical
from experiments.sweeps.grid import GAMMA, SIZE

from .paper import PAPER
from .run_points import RunPoint


@dataclass(frozen=True)
class ProductFit:
    """F = K (a / a_ref)^p (1 + b log10(omega / omega_ref)) (1 + d r^beta) fitted to the DEM.

    Attributes
    ----------
    params : dict
        ``K`` [N], ``p``, ``b``, ``d``, ``beta`` [-] (factors whose axis is missing are fixed:
        p = 0, b = 0 or d = 0).
    errors : dict
        Standard errors from the Jacobian of the relative residuals.
    a_ref, omega_ref, gamma_c : float
        Reference diameter [cm], rate [Hz] and the gamma_c [-] that defines r.
    points : list of RunPoint
        The points fitted (gamma > gamma_c).
    rms : float
        Root mean square relative residual [-].
    fitted : tuple of str
        The factors that were fitted (``"a"``, ``"omega"``, ``"r"``).
    """

    params: dict[str, float]
    errors: dict[str, float]
    a_ref: float
    omega_ref: float
    gamma_c: float
    points: list
    rms: float
    fitted: tuple[str, ...]

    def predict(self, a, omega, r) -> np.ndarray:
        """Return the fitted <F> [N] at diameters a [cm], rates omega [Hz], reduced r [-]."""
        return _product(
            self.params,
            np.asarray(a, float) / self.a_ref,
            np.log10(np.asarray(omega, float) / self.omega_ref),
            np.asarray(r, float),
        )


def _product(p: dict[str, float], a_rel, log_w, r) -> np.ndarray:
    return (
        p["K"]
        * a_rel ** p["p"]
        * (1 + p["b"] * log_w)
        * (1 + p["d"] * np.clip(r, 0, None) ** p["beta"])
    )


def fit_product(points: list[RunPoint], gamma_c: float, gamma_fitted: bool) -> ProductFit | None:
    """Fit the product form to the ``points`` above ``gamma_c`` (None: too few to fit).

    The a and omega factors are fitted where the points have >= 2 of their values, the r
    factor where they have >= 3 packing fractions and gamma_c was fitted (``gamma_fitted``).
    """
    above = [p for p in points if p.axis(GAMMA) > gamma_c and p.stat("mean")[0] > 0]
    if len(above) < 4:
        return None
    # the paper's units: a [cm] exactly as swept (1e2 * scene.tracer.diameter misses 1.93 in
    # the last bit, and a_ref looks for 1.25), omega [Hz], gamma as swept
    a = np.array([p.axis(SIZE) for p in above])
    w = np.array([p.scene.drive.frequency for p in above])
    r = critical.reduced_packing(np.array([p.axis(GAMMA) for p in above]), gamma_c)
    f = np.array([p.stat("mean")[0] for p in above])
    a_ref = 1.25 if 1.25 in a else float(np.median(a))
    values, counts = np.unique(w, return_counts=True)
    w_ref = PAPER["omega0"] if PAPER["omega0"] in w else float(values[np.argmax(counts)])
    fitted = tuple(
        name
        for name, x in (("a", a), ("omega", w), ("r", r))
        if np.unique(x).size >= (3 if name == "r" else 2) and (name != "r" or gamma_fitted)
    )
    names = [
        "K",
        *(["p"] if "a" in fitted else []),
        *(["b"] if "omega" in fitted else []),
        *(["d", "beta"] if "r" in fitted else []),
    ]
    if len(above) < len(names) + 1:
        return None
    base = {"K": float(np.median(f)), "p": 0.0, "b": 0.0, "d": 0.0, "beta": 1.0}
    x0 = [base[n] if n != "d" else 1.0 for n in names]
    args = (a / a_ref, np.log10(w / w_ref), r)

    def resid(z):
        return np.log(
            np.clip(_product({**base, **dict(zip(names, z, strict=True))}, *args), 1e-300, None)
        ) - np.log(f)

    lo = [
        1e-12
        if n in ("K", "d")
        else (
            -0.99 / max(1e-9, np.abs(args[1]).max()) if n == "b" else (0.05 if n == "beta" else -10)
        )
        for n in names
    ]
    hi = [
        np.inf if n in ("K", "d") else (0.99 / max(1e-9, np.abs(args[1]).max()) if n == "b" else 10)
        for n in names
    ]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = least_squares(resid, np.clip(x0, lo, hi), bounds=(lo, hi))
    params = {**base, **dict(zip(names, map(float, res.x), strict=True))}
    dof = max(1, len(f) - len(names))
    try:
        cov = np.linalg.pinv(res.jac.T @ res.jac) * float(res.fun @ res.fun) / dof
        errs = np.sqrt(np.clip(np.diag(cov), 0, None))
    except np.linalg.LinAlgError:
        errs = np.full(len(names), np.nan)
    errors = {
        n: (float(e) if n != "K" else float(e * params["K"]))
        for n, e in zip(names, errs, strict=True)
    }
    return ProductFit(
        params, errors, a_ref, w_ref, gamma_c, above, float(np.sqrt(np.mean(res.fun**2))), fitted
    )
