r"""Exact, event-driven simulation of the stochastic spring-failure model (paper section IV).

``n`` independent springs of stiffness :math:`k_0` push on a block that moves at speed
:math:`v`.  Spring :math:`i`, last reset at :math:`\tau_i`, carries
:math:`f_i(t) = f_0 + k_0 v (t - \tau_i)`; it fails when :math:`f_i` reaches its threshold,
resets to :math:`f_0` and draws a new threshold.  The drag force is :math:`F = \sum_i f_i`.

Because loading is linear between failures, each failure age is known in closed form, so the
simulation draws whole threshold sequences at once, turns them into failure times with one
vectorised formula per spring, merges the springs' events and evaluates :math:`F` on the
sampling grid from the merged event list -- no time step, hence no time-stepping error, and no
Python loop per event.  :func:`simulate` returns a :class:`ModelRun`, and :func:`write_run`
writes it as the project's run file (:mod:`analysis.runfile`) with every failure event.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from scipy.special import wrightomega

from analysis.errors import InputError
from analysis.gauge import Gauge, gauge_reading
from analysis.pipeline import SceneIdentity
from analysis.runfile import write_series
from analysis.series import ForceSeries

from .thresholds import Exponential, LogDecay, ThresholdLaw

#: Most springs a model may have: the paper's n is ~10, and each spring costs ~2 kB of
#: generator state before it draws anything.
MAX_SPRINGS = 1_000_000
#: What makes a model run's "scene" for the fits across runs
#: (:class:`analysis.pipeline.SceneIdentity`): every parameter of :func:`simulate` but the drive
#: speed the fits are across, the run's length, sampling, seed, method and file.
SCENE_IDENTITY = SceneIdentity(
    "model", "", ("v", "duration", "sample_dt", "burn_in", "seed", "method", "path")
)


@dataclass(frozen=True)
class SpringModel:
    """Parameters of the failure model (SI units).

    Parameters
    ----------
    n : int
        Number of springs (effective force chains).
    k0 : float
        Stiffness of one spring [N/m].
    v : float
        Block (medium) speed [m/s].
    f0 : float
        Force right after a reset [N] (the paper's small pre-load from the local pressure).
    thresholds : ThresholdLaw
        Law of the failure thresholds [N].
    decay : LogDecay or None
        Logarithmic threshold decay with the spring's age (modification II); ``None`` for
        fixed thresholds.
    reform_length : float
        Mean drive displacement [m] a failed chain stays absent before a new one forms at
        f0 (exponentially distributed: chains removed and added, so the number carrying
        force fluctuates); 0, the paper's model, re-forms it at once.
    """

    n: int = 10
    k0: float = 1.0
    v: float = 1e-3
    f0: float = 0.0
    thresholds: ThresholdLaw = field(default_factory=lambda: Exponential(0.05))
    decay: LogDecay | None = None
    reform_length: float = 0.0

    def __post_init__(self) -> None:
        if not (isinstance(self.n, int | np.integer) and 1 <= self.n <= MAX_SPRINGS):
            raise InputError(f"--n = {self.n} must be an integer in 1..{MAX_SPRINGS:.0e}")
        for name in ("k0", "v"):
            val = getattr(self, name)
            if not (math.isfinite(val) and val > 0):
                raise InputError(
                    f"--{name} = {val} must be > 0 ({'N/m' if name == 'k0' else 'm/s'})"
                )
        if not (math.isfinite(self.f0) and self.f0 >= 0):
            raise InputError(f"--f0 = {self.f0} must be >= 0 N")
        if not (math.isfinite(self.reform_length) and self.reform_length >= 0):
            raise InputError(f"--reform-length = {self.reform_length} must be >= 0 m")
        self.thresholds.mean(self.f0)  # raises if the law lies entirely below f0

    @property
    def k_eff(self) -> float:
        """Collective stiffness n k0 [N/m]: the build-up rate divided by v."""
        return self.n * self.k0

    def mean_interval(self) -> float:
        """Mean loading time between failures without decay [s] (an upper bound with it)."""
        return (self.thresholds.mean(self.f0) - self.f0) / (self.k0 * self.v)

    def as_dict(self) -> dict[str, Any]:
        """All parameters, JSON-ready, for provenance."""
        return {
            "n": int(self.n),
            "k0": self.k0,
            "v": self.v,
            "f0": self.f0,
            "thresholds": self.thresholds.spec,
            "decay": None if self.decay is None else self.decay.as_dict(),
            **({"reform_length": self.reform_length} if self.reform_length > 0 else {}),
        }


@dataclass(frozen=True)
class Failures:
    """Every failure event of a run, in time order.

    Attributes
    ----------
    time : (m,) ndarray
        Failure times [s].
    spring : (m,) ndarray of int
        Index of the failing spring.
    force : (m,) ndarray
        Force of that spring at failure, i.e. its (decayed) threshold [N].
    age : (m,) ndarray
        Loading time since its previous reset [s].
    """

    time: np.ndarray
    spring: np.ndarray
    force: np.ndarray
    age: np.ndarray


@dataclass(frozen=True)
class ModelRun:
    """A simulated force series plus its failure events.

    ``chain_force`` is the bare sum of the springs at the sample times [N] when ``series``
    is that sum read through a gauge, ``None`` when the series is the bare sum itself.
    """

    series: ForceSeries
    failures: Failures
    chain_force: np.ndarray | None = None


def write_run(path: Path, run: ModelRun, *, force: bool = False) -> Path:
    """Write a model run: the series plus every failure event under ``/model/failures``.

    A run read through a gauge also stores the bare chain force at the samples
    (``/model/chain/force`` [N]); the series' ``force`` is the gauge's reading.
    """
    f = run.failures
    groups = {
        "model/failures": {
            "time": (f.time, "s"),
            "spring": (f.spring, "1"),
            "force": (f.force, "N"),
            "age": (f.age, "s"),
        }
    }
    if run.chain_force is not None:
        groups["model/chain"] = {"force": (run.chain_force, "N")}
    return write_series(path, run.series, force=force, groups=groups)


def failure_ages(model: SpringModel, g: np.ndarray) -> np.ndarray:
    r"""Return the loading time [s] from reset to failure for drawn thresholds ``g`` [N].

    Without decay :math:`\tau = (g - f_0)/(k_0 v)`.  With the decay of
    :class:`~spring_model.thresholds.LogDecay`, write :math:`c = k_0 v \tau_1` and
    :math:`u = 1 + \tau/\tau_1`; the failure condition becomes
    :math:`c u + B \ln u = g - f_0 + c`, whose root is
    :math:`u = (B/c)\,W\!\left(\tfrac{c}{B} e^{(g - f_0 + c)/B}\right)`.  We evaluate
    :math:`W(e^z)` as the Wright omega function :math:`\omega(z)`, which is the same
    number without overflowing :math:`e^z` when :math:`B` is small.
    """
    kv = model.k0 * model.v
    excess = g - model.f0
    if model.decay is None:
        return excess / kv
    d = model.decay
    scale = g if d.mode == "multiplicative" else model.thresholds.mean(model.f0)
    b = d.amplitude * np.asarray(scale, dtype=float)
    c = kv * d.tau1
    z = (excess + c) / b + np.log(c / b)
    u = (b / c) * np.real(wrightomega(z))
    return d.tau1 * np.maximum(u - 1.0, 0.0)


def _spring_events(
    model: SpringModel, rng: np.random.Generator, t_start: float, t_end: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Failure times, ages and re-formation times of one spring over [t_start, t_end].

    Drawn in chunks; the absences after failures (``reform_length`` > 0) are drawn after
    each chunk's thresholds, so without them the stream is that of the paper's model.
    """
    times, ages, reforms, t = [], [], [], t_start
    dead = model.reform_length / model.v
    cycle = model.mean_interval() + dead
    chunk = max(64, int(1.2 * (t_end - t_start) / cycle) + 64)
    while t <= t_end:
        a = failure_ages(model, model.thresholds.sample(rng, chunk, model.f0))
        d = rng.exponential(dead, chunk) if dead > 0 else np.zeros(chunk)
        back = t + np.cumsum(a + d)  # each chain re-formed after its absence
        times.append(back - d)
        ages.append(a)
        reforms.append(back)
        t = back[-1]
        chunk = max(64, int(1.2 * (t_end - t) / max((a + d).mean(), 1e-300)) + 64)
    tt, aa, rr = np.concatenate(times), np.concatenate(ages), np.concatenate(reforms)
    keep = tt <= t_end
    return tt[keep], aa[keep], rr[(rr <= t_end) & (dead > 0)]


def simulate(
    model: SpringModel,
    *,
    duration: float,
    sample_dt: float,
    seed: int | np.random.SeedSequence = 0,
    burn_in: float | None = None,
    gauge: Gauge | None = None,
) -> ModelRun:
    r"""Simulate the model exactly and sample the summed force on a uniform grid.

    Parameters
    ----------
    model : SpringModel
        Parameters.
    duration : float
        Length of the recorded series [s].
    sample_dt : float
        Sampling interval [s]; samples are taken at ``t = 0, dt, 2 dt, ...``.
    seed : int or numpy.random.SeedSequence
        Root seed; spring ``i`` draws from the ``i``-th child of ``SeedSequence(seed)``, so
        the springs' streams are independent and the run is reproducible.
    burn_in : float, optional
        Time [s] simulated before ``t = 0`` and discarded, so the series starts near the
        stationary state rather than with every spring freshly reset.  Default: ten mean
        loading intervals.
    gauge : analysis.gauge.Gauge, optional
        Read the summed force through this gauge (:func:`analysis.gauge.gauge_reading`,
        exact for the model's piecewise-linear force with jumps at the failures), as the DEM
        reads its tracer's; ``series.force`` is then the reading and ``chain_force`` the bare
        sum.  The gauge starts one settling time (:attr:`~analysis.gauge.Gauge.settling_time`)
        before ``t = 0`` (the burn-in is lengthened to cover it if needed), so its start is
        forgotten to 1e-12 in the recorded samples.  Note the time axis: the model's force
        depends only on the displacement v t, the gauge's response on time, so to read the
        model like a DEM run give it the run's own speed and sampling interval.

    Returns
    -------
    ModelRun
        ``series.force`` [N] at ``series.time`` [s], plus the failures with ``0 <= t``.

    Notes
    -----
    With the springs' events merged in time order, let :math:`L(t) = \sum_i (t - \tau_i)`
    be the total age.  It grows at rate :math:`n` and drops by the failing spring's age at
    each event, so :math:`F(t) = n f_0 + k_0 v\,[L_k + n (t - T_k)]` with :math:`k` the last
    event before :math:`t`.  :math:`L_k` is accumulated from increments of the size of one
    loading interval, which keeps its rounding error at that scale however long the run.
    """
    _check_grid(duration, sample_dt, model)
    if burn_in is not None and not (math.isfinite(burn_in) and burn_in >= 0):
        raise InputError(f"--burn-in = {burn_in} must be a time >= 0 s")
    if not isinstance(seed, np.random.SeedSequence) and not (
        isinstance(seed, int | np.integer) and seed >= 0
    ):
        raise InputError(f"--seed = {seed} must be an integer >= 0")
    cycle = model.mean_interval() + model.reform_length / model.v
    t_start = -(10.0 * cycle if burn_in is None else float(burn_in))
    n_samples = int(math.floor(duration / sample_dt + 1e-9)) + 1
    _check_memory(model, n_samples, t_start, (n_samples - 1) * sample_dt)
    t_end = (n_samples - 1) * sample_dt
    lead = _gauge_lead(gauge, sample_dt)
    if gauge is not None:
        t_start = min(t_start, -(lead + 1) * sample_dt)
    seq = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
    per_spring = [
        _spring_events(model, np.random.default_rng(s), t_start, t_end) for s in seq.spawn(model.n)
    ]
    times = np.concatenate([e[0] for e in per_spring])
    ages = np.concatenate([e[1] for e in per_spring])
    spring = np.repeat(np.arange(model.n), [e[0].size for e in per_spring])
    order = np.argsort(times, kind="stable")
    times, ages, spring = times[order], ages[order], spring[order]
    force_at_failure = model.f0 + model.k0 * model.v * ages

    t = np.arange(-lead, n_samples) * sample_dt
    reforms = np.sort(np.concatenate([e[2] for e in per_spring]))
    if model.reform_length > 0:
        force, jumps, kinks = _force_with_absences(model, times, ages, reforms, t, t_start)
    else:
        total_age = np.cumsum(model.n * np.diff(times, prepend=t_start) - ages)
        k = _last_event_index(times + lead * sample_dt, sample_dt, n_samples + lead)
        # L_k - n T_k per event (index 0: the start), so that F needs one gather per sample
        offset = np.concatenate(([-model.n * t_start], total_age - model.n * times))
        force = model.n * model.f0 + model.k0 * model.v * (offset[k + 1] + model.n * t)
        jumps, kinks = (times, -model.k0 * model.v * ages), None
    chain = None
    if gauge is not None:
        inside = jumps[0] > t[0]
        bends = {}
        if kinks is not None:
            bent = kinks[0] > t[0]
            bends = {"kink_times": kinks[0][bent] - t[0], "kink_sizes": kinks[1][bent]}
        chain, force = (
            force[lead:],
            gauge_reading(
                force,
                sample_dt,
                gauge,
                jump_times=jumps[0][inside] - t[0],
                jump_sizes=jumps[1][inside],
                **bends,
            ).force[lead:],
        )
    t = t[lead:]

    recorded = times >= 0.0
    params = {
        **model.as_dict(),
        "duration": duration,
        "sample_dt": sample_dt,
        "burn_in": -t_start,
        "seed": _seed_repr(seed),
        "method": "event-driven exact",
        **({} if gauge is None else {"gauge": gauge.as_dict()}),
    }
    series = ForceSeries(t, force, model.v, "model", params)
    return ModelRun(
        series,
        Failures(times[recorded], spring[recorded], force_at_failure[recorded], ages[recorded]),
        chain,
    )


def _force_with_absences(model, times, ages, reforms, t, t_start):
    r"""Return the summed force at ``t`` when failed chains stay absent until they re-form.

    With :math:`a` chains present and :math:`L` their total age, :math:`F = a f_0 + k_0 v L`;
    between events L grows at rate a; a failure removes a chain and its age, a re-formation
    adds one of age 0.  Returns the force, the jumps (times [s], sizes [N]: a failure drops
    its chain's whole force, a re-formation adds f0) and the kinks (times, slope changes
    [N/s]: -+k0 v), which a gauge needs to read the series exactly.
    """
    kv = model.k0 * model.v
    when = np.concatenate([times, reforms])
    order = np.argsort(when, kind="stable")
    when = when[order]
    d_count = np.concatenate([-np.ones(times.size), np.ones(reforms.size)])[order]
    d_age = np.concatenate([-ages, np.zeros(reforms.size)])[order]
    jump = np.concatenate([-(model.f0 + kv * ages), np.full(reforms.size, model.f0)])[order]
    count = np.concatenate(([model.n], model.n + np.cumsum(d_count)))
    age = np.concatenate(([0.0], np.cumsum(count[:-1] * np.diff(when, prepend=t_start) + d_age)))
    at = np.concatenate(([t_start], when))
    dt = t[1] - t[0]
    k = _last_event_index(when - t[0], dt, t.size) + 1
    force = count[k] * model.f0 + kv * (age[k] + count[k] * (t - at[k]))
    return force, (when, jump), (when, kv * d_count)


def _gauge_lead(gauge: Gauge | None, dt: float) -> int:
    """Return the samples the gauge reads before t = 0 to forget its start (0 without one)."""
    if gauge is None:
        return 0
    if not math.isfinite(gauge.settling_time):
        raise InputError(
            f"gauge damping ratio = {gauge.damping_ratio:g} never forgets the gauge's start; "
            "give a damping ratio > 0"
        )
    return int(math.ceil(gauge.settling_time / dt))


def _last_event_index(times: np.ndarray, dt: float, n_samples: int) -> np.ndarray:
    """Index of the last event at or before each sample ``j * dt`` (-1 if none).

    On a uniform grid this is a histogram of events by first sample index followed by a
    cumulative sum -- O(samples + events), several times faster than a binary search.
    """
    first = np.clip(np.ceil(times / dt), 0, n_samples).astype(np.int64)
    counts = np.bincount(first, minlength=n_samples + 1)[:n_samples]
    return np.cumsum(counts) - 1


def _check_grid(duration: float, sample_dt: float, model: SpringModel) -> None:
    if not (math.isfinite(sample_dt) and sample_dt > 0):
        raise InputError(f"--sample-dt = {sample_dt} must be > 0 s")
    if not (math.isfinite(duration) and duration >= 15 * sample_dt):
        raise InputError(
            f"--duration = {duration} s must cover at least 16 samples of "
            f"--sample-dt = {sample_dt} s"
        )
    if duration / sample_dt > 2e8:
        raise InputError(
            f"--duration / --sample-dt = {duration / sample_dt:.3g} samples; at "
            "most 2e8 fit in memory"
        )
    if model.decay is not None and model.decay.t0 <= sample_dt:
        raise InputError(
            f"--t0 = {model.decay.t0:g} s must exceed one sample (--sample-dt = {sample_dt:g} s)"
        )


def _check_memory(model: SpringModel, n_samples: int, t_start: float, t_end: float) -> None:
    """Refuse a run whose arrays would not fit in half the machine's memory."""
    events = model.n * (t_end - t_start) / model.mean_interval()  # fewer than with decay
    need = 80.0 * events + 40.0 * n_samples + 2e3 * model.n  # ~10 f8 per event, 5 per sample
    try:
        have = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):  # not POSIX: no estimate to compare with
        return
    if need > 0.5 * have:
        raise InputError(
            f"--n {model.n}, --duration {t_end:g} s: about {need / 1e9:.3g} GB of failures "
            f"and samples (~{events:.3g} events), more than half of this machine's "
            f"{have / 1e9:.3g} GB; use fewer springs or a shorter --duration"
        )


def _seed_repr(seed) -> Any:
    if isinstance(seed, np.random.SeedSequence):
        return {"entropy": str(seed.entropy), "spawn_key": list(seed.spawn_key)}
    return int(seed)
