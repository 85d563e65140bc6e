"""Ageing, measured the way the friction literature does: slide-hold-slide.

Geng & Behringer trace the logarithmic growth of <F> with the drive rate (0.18 <F> per
decade) to slow relaxation of the force network: after Hartley et al., whose sheared and then
stopped photoelastic network weakened logarithmically over hours, their model's thresholds
*decay* as 1 - log t / log t_0 (Sec. IV), so a slower drive meets weaker chains.  The direct
test of any time dependence of the network is the slide-hold-slide protocol of rock and
granular friction (Dieterich 1972; Marone, Annu. Rev. Earth Planet. Sci. 26, 643, 1998):
drive to steady sliding, stop the drive for a hold time t_w, restart, and record the force
peak on restart against t_w -- and, as Hartley et al. did, the force the stopped network
still holds at the end of the hold.  Dieterich ageing (contacts strengthening at rest) makes
the peak grow ~ log t_w; the paper's relaxation makes the held force and the peak fall
~ log t_w; rigid Coulomb contacts (the DEM's) carry no state, and neither should depend on
t_w.

:func:`slide_hold_slide` runs the protocol on a scene: one slide from the prepared packing,
then, for each t_w, a copy of the *same* sheared state (a :class:`~dem_cell.loop.State`) held
for t_w and restarted, so the holds differ in t_w only.  The noise a peak is judged against is
the spread of the largest force in windows of the same length during the steady slide: a
change of the peak with t_w inside it is an ordinary fluctuation.  A restart from rest may
overshoot the steady level whatever t_w (every contact sticks at once): that overshoot is
reported (:attr:`SlideHoldSlide.excess`) but it is not ageing; its change with t_w is
(:attr:`SlideHoldSlide.change`), and the held force's is
(:attr:`SlideHoldSlide.relaxation_change`).  :func:`protocol_cost` estimates the cost
before a run (``dem_cell.cost``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from analysis.errors import require

from .cost import RunCost, steps_per_second
from .loop import Simulation
from .sections import Scene


@dataclass(frozen=True)
class SlideHoldSlide:
    """The restart peaks of a slide-hold-slide run against the hold time.

    Attributes
    ----------
    hold : (m,) ndarray
        Hold times t_w [s].
    peak : (m,) ndarray
        Largest gauge force within ``window`` of each restart [N].
    steady : float
        Mean gauge force over the analysed steady slide [N].
    steady_peak : float
        Mean over the steady slide of the largest force in windows of length ``window`` [N]:
        what a restart peak is without ageing.
    noise : float
        Standard deviation of those window maxima [N]: the spread of one restart peak.
    windows : int
        Window maxima the two numbers above rest on [-].
    window : float
        Length of a restart window [s].
    slope : float
        Least-squares d(peak)/d log10 t_w [N per decade] (NaN with fewer than 2 holds).
    stopped : float
        Gauge force when the plate stopped, the same for every hold [N] (NaN if not recorded).
    held : (m,) ndarray
        Gauge force at the end of each hold [N]: what the resting network still holds.
    relaxation : float
        Least-squares d(held)/d log10 t_w [N per decade] (NaN with fewer than 2 holds).
    """

    hold: np.ndarray
    peak: np.ndarray
    steady: float
    steady_peak: float
    noise: float
    windows: int
    window: float
    slope: float
    stopped: float = float("nan")
    held: np.ndarray = field(default_factory=lambda: np.array([]))
    relaxation: float = float("nan")

    @property
    def excess(self) -> np.ndarray:
        """Restart overshoot per hold, peak - steady_peak [N] (static peak, ageing or not)."""
        return self.peak - self.steady_peak

    @property
    def change(self) -> float:
        """Change of the peak over the holds, slope x decades of t_w [N]: the ageing signal."""
        positive = self.hold[self.hold > 0]
        if not np.isfinite(self.slope) or positive.size < 2:
            return float("nan")
        return float(self.slope * np.log10(positive.max() / positive.min()))

    @property
    def flat(self) -> bool:
        """No ageing: the peak changes over the holds by at most 2 ``noise``."""
        return bool(abs(self.change) <= 2 * self.noise)

    @property
    def decades(self) -> float:
        """Decades of t_w the positive holds span [-] (NaN with fewer than 2)."""
        positive = self.hold[self.hold > 0]
        return float(np.log10(positive.max() / positive.min())) if positive.size >= 2 else math.nan

    @property
    def relaxation_change(self) -> float:
        """Change of the held force over the holds, relaxation x decades of t_w [N]."""
        return float(self.relaxation * self.decades)


class _Gauge:
    """Observer recording the gauge force every ``period`` steps."""

    def __init__(self, period: int):
        self.period, self.force = period, []

    def __call__(self, sim: Simulation) -> None:
        self.force.append(sim.gauge_reading()[0])


def slide_hold_slide(
    scene: Scene,
    holds,
    *,
    slide: float,
    window: float,
    sample_steps: int = 1,
) -> SlideHoldSlide:
    """Run the slide-hold-slide protocol on ``scene`` (module docstring).

    Parameters
    ----------
    scene : Scene
        The validated scene (its packing is prepared from ``scene.run.seed``).
    holds : sequence of float
        Hold times t_w [s], each >= 0.
    slide : float
        Drive before the holds [s]; its second half is the steady slide that gives
        ``steady``, ``steady_peak`` and ``noise``.
    window : float
        Drive after each restart in which the peak is taken [s], > 0; at least 4 windows must
        fit in the second half of ``slide``.
    sample_steps : int
        Steps between force samples, >= 1.

    Returns
    -------
    SlideHoldSlide
    """
    dt = scene.solver.dt
    t_w = _holds(holds, window)
    require(sample_steps >= 1, f"sample_steps = {sample_steps} must be >= 1")
    per_window = max(1, round(window / (dt * sample_steps)))
    slide_samples = round(slide / (dt * sample_steps))
    require(
        slide_samples // 2 >= 4 * per_window,
        f"slide = {slide} s leaves fewer than 4 windows of {window} s in its second half",
    )
    sim, gauge = Simulation(scene), _Gauge(sample_steps)
    sim.run(slide_samples * sample_steps, [gauge])
    steady = np.asarray(gauge.force[slide_samples // 2 :])
    n_win = steady.size // per_window
    maxima = steady[: n_win * per_window].reshape(n_win, per_window).max(axis=1)
    state = sim.state()
    peaks, held = [], []
    for hold in t_w:
        again, after = Simulation(scene, state), _Gauge(sample_steps)
        again.hold(round(hold / dt))
        held.append(again.gauge_reading()[0])  # only the end of the hold is kept
        again.run(per_window * sample_steps, [after])
        peaks.append(max(after.force))
    peaks, held = np.asarray(peaks), np.asarray(held)
    return SlideHoldSlide(
        t_w,
        peaks,
        float(steady.mean()),
        float(maxima.mean()),
        float(maxima.std(ddof=1)),
        int(n_win),
        per_window * sample_steps * dt,
        _per_decade(t_w, peaks),
        float(gauge.force[-1]),
        held,
        _per_decade(t_w, held),
    )


def _per_decade(t_w: np.ndarray, values: np.ndarray) -> float:
    """Least-squares slope of ``values`` against log10 t_w over the positive holds."""
    positive = t_w > 0
    if np.unique(t_w[positive]).size < 2:
        return math.nan
    return float(np.polyfit(np.log10(t_w[positive]), values[positive], 1)[0])


def _holds(holds, window: float) -> np.ndarray:
    """Hold times as an array after checking them and the window (one-line errors)."""
    t_w = np.asarray(holds, float)
    require(t_w.ndim == 1 and t_w.size >= 1, "holds must be a list of hold times [s]")
    require(bool(np.all(np.isfinite(t_w) & (t_w >= 0))), f"holds = {t_w.tolist()} must be >= 0 s")
    require(window > 0, f"window = {window} s must be > 0")
    return t_w


def protocol_cost(scene: Scene, holds, *, slide: float, window: float) -> RunCost:
    """Estimate the single-core cost of :func:`slide_hold_slide` on ``scene``.

    Steps: the slide, and every hold and restart window; the throughput is the modelled
    sliding one (:func:`dem_cell.cost.steps_per_second`), which a resting hold may beat.

    Examples
    --------
    >>> from dem_cell.scene import load_scene
    >>> c = protocol_cost(load_scene("scenes/paper.toml"), [1, 10, 100], slide=40, window=2)
    >>> c.steps, round(c.core_hours, 2)
    (157000, 0.22)
    """
    dt = scene.solver.dt
    total = slide + float(np.sum(_holds(holds, window) + window))
    steps = round(total / dt)
    rate = steps_per_second(scene.disks.count)
    return RunCost(steps, scene.disks.count, rate, steps / rate / 3600.0)
