r"""The force gauge as an instrument: a force series read through a damped linear oscillator.

A gauge is a moving mass m on a spring k with viscous damping c = 2 zeta sqrt(k m); the force
F(t) the medium exerts drives it, and it reads its spring's tension k x:

.. math::  m \ddot x + c \dot x + k x = F(t), \qquad R(t) = k\,x(t).

:func:`gauge_reading` integrates this *exactly* -- the discrete-time state transition of the
oscillator, not a time stepper -- for an input that is linear between samples and may jump at
any instants in between.  That is how the spring model's chain force evolves (linear loading,
jumps at failures), and it is the first-order hold of a sampled log.  :class:`Gauge` holds the
three constants; :meth:`Gauge.from_parameters` reads them from a DEM run's stored parameters,
so the model can be read through the very gauge of the run it is compared with.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import linalg, signal

from ._validate import positive, samples
from .errors import require

#: Transients of the gauge's start are forgotten to this relative level after
#: :attr:`Gauge.settling_time` [1].
SETTLED = 1e-12


@dataclass(frozen=True)
class Gauge:
    """A damped linear force gauge (SI units).

    Parameters
    ----------
    mass : float
        Moving mass [kg] (for the DEM: the tracer disk plus the gauge's moving mass).
    stiffness : float
        Spring constant k [N/m].
    damping_ratio : float
        zeta = c / (2 sqrt(k m)) [1], >= 0 (1 is critical damping).
    """

    mass: float
    stiffness: float
    damping_ratio: float

    def __post_init__(self) -> None:
        positive(self.mass, "gauge mass", "kg")
        positive(self.stiffness, "gauge stiffness", "N/m")
        z = float(self.damping_ratio)
        require(
            math.isfinite(z) and 0.0 <= z <= 100.0,
            f"gauge damping ratio = {self.damping_ratio!r} must be in [0, 100]",
        )

    @property
    def omega(self) -> float:
        """Undamped angular frequency sqrt(k/m) [rad/s]."""
        return math.sqrt(self.stiffness / self.mass)

    @property
    def resonance(self) -> float:
        """Undamped resonance frequency sqrt(k/m)/(2 pi) [Hz] (``Scene.gauge_resonance``)."""
        return self.omega / (2 * math.pi)

    @property
    def damping(self) -> float:
        """Damping coefficient c = 2 zeta sqrt(k m) [N s/m]."""
        return 2 * self.damping_ratio * math.sqrt(self.stiffness * self.mass)

    @property
    def settling_time(self) -> float:
        """Time after which a transient has decayed to ``SETTLED`` of its start [s].

        The slowest mode decays at rate zeta omega (under- and critically damped) or
        omega (zeta - sqrt(zeta^2 - 1)) (overdamped); infinite without damping.
        """
        z, w = self.damping_ratio, self.omega
        rate = z * w if z <= 1 else w * (z - math.sqrt(z * z - 1))
        return math.inf if rate == 0 else -math.log(SETTLED) / rate

    def as_dict(self) -> dict[str, float]:
        """Parameters for provenance records (SI)."""
        return {
            "mass_kg": self.mass,
            "stiffness_N_per_m": self.stiffness,
            "damping_ratio": self.damping_ratio,
            "resonance_hz": self.resonance,
        }

    @classmethod
    def from_parameters(cls, parameters: dict[str, Any], source: str = "run") -> Gauge:
        """Return the gauge of a DEM run, from its stored ``parameters`` (``read_series``).

        The moving mass is the run's ``tracer_mass_kg`` (tracer disk plus gauge mass, as the
        DEM's gauge carries both), k and zeta its scene's ``gauge`` table.
        """
        scene = parameters.get("scene", {})
        table = scene.get("gauge", {}) if isinstance(scene, dict) else {}
        try:
            return cls(
                float(parameters["tracer_mass_kg"]),
                float(table["stiffness_N_per_m"]),
                float(table["damping_ratio"]),
            )
        except (KeyError, TypeError, ValueError):
            require(
                False,
                f"{source}: no gauge stored (needs tracer_mass_kg and scene.gauge."
                "stiffness_N_per_m, damping_ratio: a DEM run file)",
            )
            raise  # unreachable: require raised


@dataclass(frozen=True)
class GaugeReading:
    """A force series as the gauge reads it.

    Attributes
    ----------
    force : (n,) ndarray
        Reading k x at the sample times [N].
    deflection : (n,) ndarray
        Spring deflection x [m].
    velocity : (n,) ndarray
        Velocity of the moving mass dx/dt [m/s].
    gauge : Gauge
        The gauge.
    """

    force: np.ndarray
    deflection: np.ndarray
    velocity: np.ndarray
    gauge: Gauge


def transition(gauge: Gauge, h: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    r"""Exact one-step maps of the gauge state z = (x, dx/dt) over a time ``h`` [s].

    For the input F(t_0 + s) = a + sigma s on [0, h],
    z(h) = Phi z(0) + G0 a + G1 sigma with Phi = exp(A h), G0 = int_0^h exp(A u) B du,
    G1 = int_0^h exp(A u) (h - u) B du, A = [[0, 1], [-k/m, -c/m]], B = (0, 1/m).  All three
    come from one matrix exponential of the augmented generator (Van Loan, 1978), which is
    exact for the under-, critically and overdamped gauge alike.

    Returns
    -------
    Phi : (2, 2) ndarray
    G0 : (2,) ndarray
        [m/N, m/(N s)].
    G1 : (2,) ndarray
        [m s/N, m/N].
    """
    g = gauge
    aug = np.zeros((4, 4))
    aug[:2, :2] = [[0.0, 1.0], [-g.stiffness / g.mass, -g.damping / g.mass]]
    aug[1, 2] = 1.0 / g.mass  # input a (constant), held in state 2
    aug[2, 3] = 1.0  # state 2 grows by sigma per second: state 3 holds sigma
    e = linalg.expm(aug * h)
    return e[:2, :2], e[:2, 2], e[:2, 3]


def step_response(gauge: Gauge, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    r"""State (x [m], dx/dt [m/s]) a time ``s`` [s] after a unit step of force (1 N) at rest.

    Closed form :math:`x = [1 - e^{-\zeta\omega s}(C(y) + \zeta\omega s\,S(y))]/k`,
    :math:`\dot x = \omega^2 s\,e^{-\zeta\omega s} S(y)/k` with :math:`y = \omega_d s`, where
    for zeta < 1 :math:`\omega_d = \omega\sqrt{1-\zeta^2}`, C = cos, S(y) = sin(y)/y, and for
    zeta > 1 :math:`\omega_d = \omega\sqrt{\zeta^2-1}`, C = cosh, S(y) = sinh(y)/y; both give
    the critical case at y = 0.  Written with S(y) there is no cancellation near zeta = 1.
    """
    g = gauge
    s = np.asarray(s, dtype=float)
    z, w = g.damping_ratio, g.omega
    c, sy, decay = _kernel(g, s)
    x = (1.0 - decay * (c + z * w * s * sy)) / g.stiffness
    v = w * w * s * decay * sy / g.stiffness
    return x, v


def _kernel(g: Gauge, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return C(y), S(y) and exp(-zeta omega s), shared by the step and ramp responses."""
    z, w = g.damping_ratio, g.omega
    y = w * math.sqrt(abs(1.0 - z * z)) * s
    if z <= 1.0:
        c, sy = np.cos(y), np.sinc(y / math.pi)
    else:
        c, sy = np.cosh(y), np.where(y > 1e-8, np.sinh(y) / np.where(y > 0, y, 1.0), 1.0)
    return c, sy, np.exp(-z * w * s)


def ramp_response(gauge: Gauge, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    r"""State (x [m], dx/dt [m/s]) a time ``s`` [s] after a unit ramp of force (1 N/s) at rest.

    The time integral of :func:`step_response`:
    :math:`x = [s - 2\zeta/\omega + e^{-\zeta\omega s}(2\zeta/\omega\,C(y)
    + (2\zeta^2 - 1)\,s\,S(y))]/k` and :math:`\dot x` the step response's x, with y, C and
    S as there (so the under-, critically and overdamped gauge share one formula).
    """
    g = gauge
    s = np.asarray(s, dtype=float)
    z, w = g.damping_ratio, g.omega
    c, sy, decay = _kernel(g, s)
    x = (s - 2 * z / w + decay * (2 * z / w * c + (2 * z * z - 1) * s * sy)) / g.stiffness
    return x, step_response(gauge, s)[0]


def gauge_reading(
    force,
    dt: float,
    gauge: Gauge,
    *,
    jump_times=None,
    jump_sizes=None,
    kink_times=None,
    kink_sizes=None,
) -> GaugeReading:
    r"""Read a force series through a damped linear gauge, integrated exactly.

    Parameters
    ----------
    force : (n,) array_like
        The input force F at the sample times t_j = j dt [N] (the value just after any jump
        at t_j).
    dt : float
        Sampling interval [s].
    gauge : Gauge
        The instrument.
    jump_times : (m,) array_like, optional
        Instants in (0, (n - 1) dt] [s] at which F jumps; between them and the samples F is
        linear.  Without jumps the input is the first-order hold of ``force``.
    jump_sizes : (m,) array_like, optional
        The jumps F(T+) - F(T-) [N] (negative for a release).
    kink_times, kink_sizes : (q,) array_like, optional
        Instants in (0, (n - 1) dt] [s] at which the slope of F changes, and the changes
        dF/dt(T+) - dF/dt(T-) [N/s] (a chain that forms or fails changes the loading rate).

    Returns
    -------
    GaugeReading
        The reading k x [N], deflection [m] and velocity [m/s] at the sample times.

    Notes
    -----
    Over the interval (t_j, t_{j+1}] the input is a_j + sigma_j (t - t_j) plus the jumps
    Delta_e at T_e and the ramps rho_q (t - T_q) from the kinks T_q inside it, with
    sigma_j = (F_{j+1} - F_j - sum Delta_e - sum rho_q (t_{j+1} - T_q))/dt, so

    .. math::  z_{j+1} = \Phi z_j + G_0 a_j + G_1 \sigma_j + \sum_e \Delta_e\,s(t_{j+1} - T_e)
               + \sum_q \rho_q\,r(t_{j+1} - T_q),

    with the maps of :func:`transition`, the step response s of :func:`step_response` and the
    ramp response r of :func:`ramp_response`:
    exact for this input (no time step; only rounding).  The recursion has constant
    coefficients, so it runs as a second-order IIR filter (:func:`scipy.signal.lfilter`).
    The gauge starts in the steady state of the first interval's ramp -- deflection
    (a_0 - c sigma_0 / k)/k, velocity sigma_0/k -- i.e. as if it had read that ramp forever;
    a different history is forgotten after :attr:`Gauge.settling_time`.

    Examples
    --------
    A ramp is read with the lag c/k of the damper: 2 zeta / omega seconds behind.

    >>> g = Gauge(mass=5e-3, stiffness=1000.0, damping_ratio=0.5)
    >>> t = np.arange(100) * 1e-3
    >>> r = gauge_reading(2.0 * t, 1e-3, g)
    >>> bool(np.allclose(r.force, 2.0 * (t - 2 * 0.5 / g.omega)))
    True
    """
    f = samples(force, "force", min_size=2)
    dt = positive(dt, "dt", "s")
    phi, g0, g1 = transition(gauge, dt)
    times = np.zeros(0) if jump_times is None else np.asarray(jump_times, dtype=float).ravel()
    sizes = np.zeros(0) if jump_sizes is None else np.asarray(jump_sizes, dtype=float).ravel()
    require(
        times.shape == sizes.shape,
        f"jump_times and jump_sizes must have one entry each, got {times.size} and {sizes.size}",
    )
    t_end = (f.size - 1) * dt
    require(
        bool(np.all((times > 0) & (times <= t_end * (1 + 1e-12)))) and np.isfinite(sizes).all(),
        f"jump_times must lie in (0, {t_end:g}] s and jump_sizes be finite",
    )
    kt = np.zeros(0) if kink_times is None else np.asarray(kink_times, dtype=float).ravel()
    ks = np.zeros(0) if kink_sizes is None else np.asarray(kink_sizes, dtype=float).ravel()
    require(
        kt.shape == ks.shape
        and bool(np.all((kt > 0) & (kt <= t_end * (1 + 1e-12))))
        and np.isfinite(ks).all(),
        f"kink_times must lie in (0, {t_end:g}] s, one finite kink_size [N/s] each",
    )
    # interval j = (t_j, t_{j+1}] holds the jumps and kinks with ceil(T/dt) = j + 1
    k = np.clip(np.ceil(times / dt - 1e-9).astype(np.int64) - 1, 0, f.size - 2)
    q = np.clip(np.ceil(kt / dt - 1e-9).astype(np.int64) - 1, 0, f.size - 2)
    lag = (q + 1) * dt - kt
    jumped = np.bincount(k, weights=sizes, minlength=f.size - 1)
    ramped = np.bincount(q, weights=ks * lag, minlength=f.size - 1)
    sigma = (np.diff(f) - jumped - ramped) / dt
    ux, uv = step_response(gauge, (k + 1) * dt - times)
    rx, rv = ramp_response(gauge, lag)
    w = np.outer(f[:-1], g0) + np.outer(sigma, g1)
    w[:, 0] += np.bincount(k, weights=sizes * ux, minlength=f.size - 1)
    w[:, 1] += np.bincount(k, weights=sizes * uv, minlength=f.size - 1)
    w[:, 0] += np.bincount(q, weights=ks * rx, minlength=f.size - 1)
    w[:, 1] += np.bincount(q, weights=ks * rv, minlength=f.size - 1)
    z0 = np.array(
        [
            (f[0] - gauge.damping * sigma[0] / gauge.stiffness) / gauge.stiffness,
            sigma[0] / gauge.stiffness,
        ]
    )
    x, v = _propagate(phi, z0, w)
    return GaugeReading(gauge.stiffness * x, x, v, gauge)


def _propagate(phi: np.ndarray, z0: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Solve z_{j+1} = Phi z_j + w_j from z_0 for both state components, as IIR filters.

    With u_0 = z_0 and u_j = w_{j-1}, z_j = Phi z_{j-1} + u_j has the transfer matrix
    (I - Phi p)^{-1} = adj(I - Phi p) / det(I - Phi p) in the delay p.
    """
    u = np.vstack([z0, w])
    den = [1.0, -np.trace(phi), np.linalg.det(phi)]
    x = signal.lfilter([1.0, -phi[1, 1]], den, u[:, 0]) + signal.lfilter(
        [0.0, phi[0, 1]], den, u[:, 1]
    )
    v = signal.lfilter([0.0, phi[1, 0]], den, u[:, 0]) + signal.lfilter(
        [1.0, -phi[0, 0]], den, u[:, 1]
    )
    return x, v
