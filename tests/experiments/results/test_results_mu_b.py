"""The mu_b section: paired runs at two plate frictions, statistic by statistic."""

from pathlib import Path

import numpy as np
import pytest

from experiments.comparison.run_points import RunPoint
from experiments.results import mu_b
from experiments.sweeps.layout import Status


def _point(sweep, gamma, seed, mu, summary):
    scene = {"disks": {"packing_fraction": gamma}, "friction": {"substrate": mu}}
    return RunPoint(
        sweep,
        f"gamma{gamma}_r{seed}",
        Status.OK,
        {"scene": scene, "seed": seed, "summary": summary},
        Path("/none"),
        0.0,
    )


def pairs(factor):
    """Packing and repeat where mu_b multiplies every force by ``factor`` and nothing else."""
    rng = np.random.default_rng(0)
    out = []
    for gamma in (0.6, 0.7, 0.8):
        for seed in range(4):
            base = {
                "mean": rng.uniform(0.05, 0.2),
                "dt": 0.008,
                "psd_exponent": -2 + 0.1 * rng.normal(),
                "correlation_length": 0.003,
                # a run record's summary nests the event statistics (RunSummary.to_dict)
                "avalanches": {"mean_duration": 0.024, "rate_peak": 1.0},
            }
            base["std"] = 0.5 * base["mean"]
            rep = dict(
                base,
                mean=factor * base["mean"],
                std=factor * base["std"],
                avalanches={"mean_duration": 0.024, "rate_peak": factor},
            )
            out += [
                _point("packing", gamma, seed, 0.39, base),
                _point("packing_mu", gamma, seed, 0.34, rep),
            ]
    return out


class TestPairedChanges:
    def test_a_pure_force_scale_moves_only_the_scale(self):
        # mu_b as a pure factor 0.9 on every force: ln <F> and ln k_eff change by ln 0.9
        # exactly in every pair (so the interval is that point), the shape statistics by 0.
        pts = pairs(0.9)
        ch = mu_b.paired_changes(pts[::2], pts[1::2])
        assert ch["ln_mean"].change == pytest.approx(np.log(0.9), rel=1e-12)
        assert ch["ln_k_eff"].change == pytest.approx(np.log(0.9), rel=1e-12)
        assert not ch["ln_mean"].unchanged
        for name in ("cv", "psd_exponent", "ln_dx_c", "release_samples"):
            assert ch[name].change == pytest.approx(0, abs=1e-12) and ch[name].unchanged
        assert ch["cv"].pairs == 12

    def test_section_states_each_row(self):
        body = mu_b.section(pairs(0.9)).body
        assert "| spectral exponent | packing (mu_b = 0.39), tracer (not run) |" in body
        assert "rate study (its mu_b read from its run files" in body
        assert "no: mu_b does not move it at this resolution" in body

    def test_without_pairs_each_sweep_is_held_to_the_shipped_mu_b(self):
        # no pairs: the section lists each sweep's plate friction against scenes/paper.toml's
        # 0.34 and asks for a rerun of the one that ran elsewhere, never a paired change
        sec = mu_b.section(pairs(0.9)[::2])
        assert "| `packing` | 0.39 | **no** |" in sec.body
        assert "`packing` ran at another mu_b: rerun" in sec.body and "95 %" not in sec.body
        shipped = mu_b.section(pairs(0.9)[1::2]).body
        assert "| `packing_mu` | 0.34 | yes |" in shipped
        assert "Every row above rests on runs at the shipped value" in shipped
