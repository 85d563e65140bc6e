"""Synthetic force series with known answers, shared by the analysis tests."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import lfilter


def make_ou(
    n: int, tau: float, dt: float, var: float = 1.0, mean: float = 0.0, seed: int = 0
) -> np.ndarray:
    """Ornstein-Uhlenbeck series sampled exactly: the AR(1) x_{k+1} = phi x_k + e_k.

    phi = exp(-dt/tau), e_k ~ N(0, var (1 - phi^2)), x_0 ~ N(0, var) (stationary start), so
    C(k dt) = var phi^k = var exp(-k dt / tau) exactly, with no time-stepping error.
    """
    rng = np.random.default_rng(seed)
    phi = np.exp(-dt / tau)
    e = rng.normal(size=n) * np.sqrt(var * (1 - phi**2))
    e[0] = rng.normal() * np.sqrt(var)
    return mean + lfilter([1.0], [1.0, -phi], e)


def ar1_psd(freq, tau: float, dt: float, var: float = 1.0) -> np.ndarray:
    """Exact one-sided PSD of the sampled OU process (discrete Lorentzian) [unit^2/Hz].

    Wiener-Khinchin on C(k) = var phi^|k|:
    S(f) = 2 dt var (1 - phi^2) / |1 - phi e^{-i 2 pi f dt}|^2.
    """
    phi = np.exp(-dt / tau)
    return 2 * dt * var * (1 - phi**2) / np.abs(1 - phi * np.exp(-2j * np.pi * freq * dt)) ** 2


@pytest.fixture
def ou():
    """Factory fixture for OU series (see :func:`make_ou`)."""
    return make_ou


@pytest.fixture
def white():
    """Factory: Gaussian white noise of standard deviation ``sd``."""

    def make(n: int, sd: float = 1.0, mean: float = 0.0, seed: int = 0) -> np.ndarray:
        return mean + sd * np.random.default_rng(seed).normal(size=n)

    return make


@pytest.fixture
def random_walk():
    """Factory: cumulative sum of unit Gaussian steps (P ~ 1/sin^2(pi f dt) ~ f^-2)."""

    def make(n: int, seed: int = 0) -> np.ndarray:
        return np.cumsum(np.random.default_rng(seed).normal(size=n))

    return make


@pytest.fixture
def ar1_spectrum():
    """The exact AR(1) spectrum function (see :func:`ar1_psd`)."""
    return ar1_psd
