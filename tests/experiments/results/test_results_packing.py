"""The packing sweep's section: the table per gamma, no verdicts, and its stationarity prose."""

from pathlib import Path

import numpy as np

from analysis.runfile import write_series
from analysis.series import GF, ForceSeries
from experiments.comparison.run_points import RunPoint
from experiments.results import packing
from experiments.results.onset import PAPER_FLOOR_GF
from experiments.results.packing import stationarity_text

GAMMAS = np.round(np.linspace(0.56, 0.80, 13), 3)


def point(sweep, i, scene, mean, std=None):
    record = {"scene": scene, "seed": i % 3, "summary": {"mean": mean, "std": std or mean / 2}}
    return RunPoint(sweep, f"p{i}", "ok", record, Path("none.h5"), 0.0)


def packing_points(law, noise=0.03, seed=0):
    """Three replicas per gamma, each <F> = law(gamma) [gf] times a lognormal scatter."""
    rng = np.random.default_rng(seed)
    return [
        point(
            "packing",
            3 * k + r,
            {"disks": {"packing_fraction": float(g)}},
            law(g) * GF * float(np.exp(rng.normal(0, noise))),
        )
        for k, g in enumerate(GAMMAS)
        for r in range(3)
    ]


def paper_law(g):
    # the paper's Eq. 3 shape at its reference rate: linear from ~0 to F_c below gamma_c, then
    # F_c + d r^1.529 above (F in gf, F_c = 2.46 gf)
    r = (g - 0.645) / 0.645
    return np.where(
        g < 0.645,
        0.3 + (PAPER_FLOOR_GF - 0.3) * (g - 0.56) / 0.085,
        PAPER_FLOOR_GF * (1 + 174.91 / 2.502 * np.clip(r, 0, None) ** 1.529),
    )


def rows(section):
    return {r.quantity: r for r in section.rows}


def test_the_packing_section_describes_and_leaves_the_verdicts_to_the_onset_section():
    sec = packing.section(packing_points(paper_law))
    assert not sec.rows and not sec.figures
    assert "| 0.645 |" not in sec.body and "| 0.56 | 3 |" in sec.body


SPEED, DT, DURATION = 0.01, 0.1, 40.0  # m/s, s, s: 0.40 m of drive, 400 samples


def test_a_flat_run_levels_off_in_every_band(tmp_path):
    # a constant force at a different level per run (the limit case): every third equals the
    # whole mean exactly, last minus middle is 0 +- 0, so every band must read "levels off"
    done = []
    for k, g in enumerate((0.58, 0.60, 0.62, 0.64, 0.68, 0.70, 0.72, 0.70, 0.76, 0.78, 0.8, 0.8)):
        t = np.arange(0, DURATION, DT)
        f = np.full(t.size, 0.01 * (k + 1))
        path = write_series(tmp_path / f"p{k}.h5", ForceSeries(t, f, speed=SPEED, source="t"))
        record = {
            "scene": {"disks": {"packing_fraction": g}},
            "seed": k,
            "summary": {"mean": float(f.mean())},
        }
        done.append(RunPoint("packing", f"p{k}", "ok", record, path, 0.0))
    text = stationarity_text(done)
    assert text.count("(levels off)") == 3
    assert "still changing" not in text
