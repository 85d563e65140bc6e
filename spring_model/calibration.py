"""The calibrated spring-failure model: its parameters with standard errors, and the model.

:class:`Calibration` is what :func:`spring_model.calibrate.calibrate` returns: n, k_eff, k0, f0,
the threshold law and (if rate dependent) the decay time, with their standard errors in SI units;
it builds the calibrated :class:`~spring_model.model.SpringModel` and writes itself as JSON.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

from analysis.errors import InputError

from .model import SpringModel
from .thresholds import Exponential, LogDecay, Uniform


@dataclass(frozen=True)
class Calibration:
    """Calibrated model parameters with standard errors (SI units).

    Attributes
    ----------
    n, n_err : float
        Effective number of springs [1].
    k_eff, k_eff_err : float
        Collective stiffness n k0 [N/m].
    k0, k0_err : float
        Stiffness of one spring [N/m].
    f0, f0_err : float
        Reset force [N].
    law : str
        Threshold law as a ``--thresholds`` spec (thresholds g = f0 + excess) [N].
    law_params, law_params_err : dict
        Parameters of the excess law [N].
    chi2 : dict
        Chi-square per degree of freedom of each family tried.
    t0, t0_err : float or None
        Decay time [s] if a rate dependence was found and fitted.
    tau1 : float or None
        The microscopic decay time used [s] (the sampling interval).
    speeds : list of float
        Drive speeds of the runs [m/s].
    method : str
        The estimator used, ``"moments"`` or ``"coarse"``.
    notes : dict of str -> str
        How an uncertainty was had, or why a value is NaN (``None`` in JSON), by field name.
    """

    n: float
    n_err: float
    k_eff: float
    k_eff_err: float
    k0: float
    k0_err: float
    f0: float
    f0_err: float
    law: str
    law_params: dict[str, float]
    law_params_err: dict[str, float]
    chi2: dict[str, float]
    t0: float | None
    t0_err: float | None
    tau1: float | None
    speeds: list[float]
    method: str = "moments"
    notes: dict[str, str] = field(default_factory=dict)

    def model(self, v: float | None = None) -> SpringModel:
        """Build the calibrated model (n rounded to an integer >= 1) at speed ``v`` [m/s].

        Raises
        ------
        InputError
            If f0 < 0: a negative reset force has no spring model.  It is refused, never
            raised to 0 (that changes <F> = n (f0 + m) behind the user's back); the
            calibration by simulation (:mod:`spring_model.simulated`) fits with f0 >= 0 as
            a constraint.
        """
        if not self.f0 >= 0:
            raise InputError(
                f"f0 = {self.f0:.3g} N (+- {self.f0_err:.2g}) from the {self.method} "
                "estimator is < 0 and has no spring model; calibrate by simulation "
                "(dragcell calibrate --by-simulation), which fits f0 >= 0 as a constraint"
            )
        n = max(1, int(round(self.n)))
        p, f0 = self.law_params, self.f0
        if self.law.startswith("exponential"):
            law = Exponential(p["mean"], offset=f0)
        else:
            law = Uniform(f0 + p["lower"], f0 + p["upper"])
        decay = None if self.t0 is None else LogDecay(self.t0, self.tau1)
        return SpringModel(
            n=n, k0=self.k_eff / n, v=v or max(self.speeds), f0=f0, thresholds=law, decay=decay
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary, with the units of every field."""
        out = asdict(self)
        out["units"] = {
            "n": "1",
            "k_eff": "N/m",
            "k0": "N/m",
            "f0": "N",
            "law_params": "N",
            "t0": "s",
            "tau1": "s",
            "speeds": "m/s",
        }
        return out
