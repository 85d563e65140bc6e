"""Failure-threshold laws of the spring model and the logarithmic threshold decay.

A law draws the force [N] at which a freshly reset spring will fail.  Every draw is conditioned
on exceeding the reset force f0 (a chain that forms at f0 cannot fail below it), so a law whose
support reaches below f0 is truncated there rather than producing zero-length loading cycles.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import stats

from analysis.errors import InputError


class ThresholdLaw:
    """Base class: a distribution of failure thresholds g [N]."""

    @property
    def spec(self) -> str:
        """The law as a command-line spec string."""
        raise NotImplementedError

    def ppf(self, u: np.ndarray, floor: float = -np.inf) -> np.ndarray:
        """Quantile function [N] of the law conditioned on ``g > floor``, at ``u`` in [0, 1)."""
        raise NotImplementedError

    def sample(self, rng: np.random.Generator, size: int, floor: float) -> np.ndarray:
        """Draw ``size`` thresholds [N] from the law conditioned on ``g > floor``.

        Inverse-CDF sampling, so that every law consumes exactly one uniform per draw.
        """
        return self.ppf(rng.random(size), floor)

    def mean(self, floor: float = -np.inf) -> float:
        """Mean threshold [N] of the law conditioned on ``g > floor``."""
        raise NotImplementedError

    def moment2(self, floor: float = -np.inf) -> float:
        """Second moment E[g^2] [N^2] conditioned on ``g > floor``."""
        raise NotImplementedError

    def sf(self, g: np.ndarray, floor: float = -np.inf) -> np.ndarray:
        """Survival function P(threshold > g) conditioned on ``g > floor``."""
        raise NotImplementedError

    def as_dict(self) -> dict[str, Any]:
        """Parameters for provenance records."""
        return {"law": self.spec}


@dataclass(frozen=True)
class Uniform(ThresholdLaw):
    """Thresholds uniform on [g0, g1] [N] (the original model of Kahng et al.).

    ``g0 == g1`` is allowed: every spring then fails at the same force, the sawtooth limit.
    """

    g0: float
    g1: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.g0) and math.isfinite(self.g1)) or self.g0 < 0:
            raise InputError(f"uniform thresholds need finite 0 <= g0, got g0={self.g0}")
        if self.g1 < self.g0:
            raise InputError(f"uniform thresholds need g1 >= g0, got g0={self.g0} > g1={self.g1}")

    @property
    def spec(self) -> str:  # noqa: D102
        return f"uniform:{self.g0:g},{self.g1:g}"

    def _bounds(self, floor: float) -> tuple[float, float]:
        lo = max(self.g0, floor)
        if lo >= self.g1 and not (self.g0 == self.g1 and floor < self.g0):
            raise InputError(
                f"uniform thresholds [{self.g0:g}, {self.g1:g}] lie entirely at "
                f"or below f0 = {floor:g} N; every spring would fail at once"
            )
        return lo, self.g1

    def ppf(self, u, floor=-np.inf):  # noqa: D102
        lo, hi = self._bounds(floor)
        return lo + (hi - lo) * np.asarray(u)

    def mean(self, floor=-np.inf):  # noqa: D102
        lo, hi = self._bounds(floor)
        return 0.5 * (lo + hi)

    def moment2(self, floor=-np.inf):  # noqa: D102
        lo, hi = self._bounds(floor)
        return (lo * lo + lo * hi + hi * hi) / 3.0

    def sf(self, g, floor=-np.inf):  # noqa: D102
        lo, hi = self._bounds(floor)
        if hi == lo:
            return (np.asarray(g) < lo).astype(float)
        return np.clip((hi - np.asarray(g)) / (hi - lo), 0.0, 1.0)


@dataclass(frozen=True)
class Exponential(ThresholdLaw):
    """Thresholds g = offset + X with X exponential of mean ``mean`` [N] (modification I).

    Conditioning on g > f0 keeps the law exponential (memorylessness): above
    max(offset, f0) the excess has the same mean.
    """

    mean_excess: float
    offset: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.mean_excess) and self.mean_excess > 0):
            raise InputError(f"exponential thresholds need MEAN > 0, got {self.mean_excess}")
        if not (math.isfinite(self.offset) and self.offset >= 0):
            raise InputError(f"exponential thresholds need OFFSET >= 0, got {self.offset}")

    @property
    def spec(self) -> str:  # noqa: D102
        return f"exponential:{self.mean_excess:g},{self.offset:g}"

    def ppf(self, u, floor=-np.inf):  # noqa: D102
        return max(self.offset, floor) - self.mean_excess * np.log1p(-np.asarray(u))

    def mean(self, floor=-np.inf):  # noqa: D102
        return max(self.offset, floor) + self.mean_excess

    def moment2(self, floor=-np.inf):  # noqa: D102
        lo, m = max(self.offset, floor), self.mean_excess
        return lo * lo + 2 * lo * m + 2 * m * m

    def sf(self, g, floor=-np.inf):  # noqa: D102
        lo = max(self.offset, floor)
        return np.minimum(1.0, np.exp(-(np.asarray(g, dtype=float) - lo) / self.mean_excess))


@dataclass(frozen=True)
class ScipyLaw(ThresholdLaw):
    """Any frozen ``scipy.stats`` continuous distribution, truncated above the floor.

    Draws use the inverse CDF on [F(floor), 1], which is exact for any law with a ``ppf``.
    """

    dist: Any
    label: str = "scipy"

    def __post_init__(self) -> None:
        if not hasattr(self.dist, "ppf") or not hasattr(self.dist, "cdf"):
            raise InputError("a scipy threshold law must be a frozen scipy.stats distribution")

    @property
    def spec(self) -> str:  # noqa: D102
        return self.label

    def _cdf_floor(self, floor: float) -> float:
        c = float(self.dist.cdf(floor)) if np.isfinite(floor) else 0.0
        if c >= 1.0:
            raise InputError(f"threshold law {self.label} lies entirely below f0 = {floor:g} N")
        return c

    def ppf(self, u, floor=-np.inf):  # noqa: D102
        c = self._cdf_floor(floor)
        return self.dist.ppf(c + (1.0 - c) * np.asarray(u))

    def mean(self, floor=-np.inf):  # noqa: D102
        lb = max(floor, self.dist.support()[0])
        return float(self.dist.expect(lambda x: x, lb=lb, conditional=True))

    def moment2(self, floor=-np.inf):  # noqa: D102
        lb = max(floor, self.dist.support()[0])
        return float(self.dist.expect(lambda x: x * x, lb=lb, conditional=True))

    def sf(self, g, floor=-np.inf):  # noqa: D102
        c = self._cdf_floor(floor)
        return np.clip(self.dist.sf(np.maximum(g, floor)) / (1.0 - c), 0.0, 1.0)


@dataclass(frozen=True)
class LogDecay:
    r"""Logarithmic decay of a spring's threshold with its age (modification II).

    The paper writes :math:`g(t) = 1 - \log t / \log t_0` in units of its time step: the
    threshold falls from its full value at one step to zero at :math:`t_0`.  We read ``t`` as
    the age of the spring (time since its last reset) and regularise the logarithm at zero age
    with the microscopic time :math:`\tau_1` (the paper's time step):

    .. math::  g_i(\tau) = g_i - B_i \,\ln(1 + \tau/\tau_1), \qquad
               A = 1/\ln(1 + t_0/\tau_1),

    with two readings of how the drawn value :math:`g_i` and the decay combine:

    * ``"multiplicative"`` (default): :math:`B_i = A\,g_i`, i.e.
      :math:`g_i(\tau) = g_i\,[1 - \ln(1+\tau/\tau_1)/\ln(1+t_0/\tau_1)]` -- the paper's
      formula scaled by the drawn threshold; every threshold reaches zero at age :math:`t_0`.
    * ``"additive"``: :math:`B_i = A\,\bar g` with :math:`\bar g` the law's mean -- the same
      absolute decay for every spring, the paper's formula shifted by :math:`g_i - \bar g`.

    For :math:`\tau \gg \tau_1` both are the paper's :math:`1 - \log t/\log t_0` law.  The
    failure age solves :math:`f_0 + k_0 v \tau = g_i - B_i \ln(1 + \tau/\tau_1)`, a line
    against a logarithm, whose root is closed-form through the Lambert W function; see
    :func:`spring_model.model.failure_ages`.

    Parameters
    ----------
    t0 : float
        Decay time [s] at which the decaying part equals the full threshold (paper: about
        10^5 time steps).
    tau1 : float
        Microscopic time [s] regularising the logarithm (the paper's time step).
    mode : {"multiplicative", "additive"}
    """

    t0: float
    tau1: float
    mode: str = "multiplicative"

    def __post_init__(self) -> None:
        if self.mode not in ("multiplicative", "additive"):
            raise InputError(f"decay mode {self.mode!r} is not 'multiplicative' or 'additive'")
        if not (math.isfinite(self.tau1) and self.tau1 > 0):
            raise InputError(f"tau1 = {self.tau1} must be a positive time [s]")
        if not (math.isfinite(self.t0) and self.t0 > self.tau1):
            raise InputError(
                f"t0 = {self.t0:g} s must exceed tau1 = {self.tau1:g} s (one "
                "sample): the threshold would have decayed before the first step"
            )

    @property
    def amplitude(self) -> float:
        """A = 1/ln(1 + t0/tau1), the fractional decay per e-fold of age [1]."""
        return 1.0 / math.log1p(self.t0 / self.tau1)

    def as_dict(self) -> dict[str, Any]:
        """Parameters for provenance records."""
        return {"t0": self.t0, "tau1": self.tau1, "mode": self.mode}


def parse_law(text: str) -> ThresholdLaw:
    """Parse a command-line threshold spec.

    ``uniform:G0,G1`` | ``exponential:MEAN[,OFFSET]`` | ``scipy:NAME:key=value,...``
    (e.g. ``scipy:gamma:a=2,scale=0.02``), all forces in newtons.
    """
    name, _, rest = text.partition(":")
    try:
        if name == "uniform":
            g0, g1 = (float(x) for x in rest.split(","))
            return Uniform(g0, g1)
        if name == "exponential":
            vals = [float(x) for x in rest.split(",")]
            if len(vals) not in (1, 2):
                raise ValueError
            return Exponential(*vals)
        if name == "scipy":
            dname, _, kws = rest.partition(":")
            kwargs = {k: float(v) for k, v in (kv.split("=") for kv in kws.split(",") if kv)}
            if not hasattr(stats, dname) or not hasattr(getattr(stats, dname), "freeze"):
                raise InputError(f"--thresholds: scipy.stats has no distribution {dname!r}")
            return ScipyLaw(getattr(stats, dname)(**kwargs), label=text)
    except (ValueError, TypeError) as exc:
        if isinstance(exc, InputError):
            raise
        raise InputError(
            f"--thresholds {text!r}: expected uniform:G0,G1, exponential:MEAN"
            "[,OFFSET] or scipy:NAME:key=value,..."
        ) from None
    raise InputError(
        f"--thresholds: unknown threshold law {name!r} (allowed: uniform, exponential, scipy)"
    )
