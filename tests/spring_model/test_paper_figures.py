"""The model figures: a k_eff fit far from the model's truth says so on the figure."""

import doctest

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402

import spring_model.paper_figures as figures  # noqa: E402
from analysis.fits import LinearFit  # noqa: E402


class TestKEffNote:
    def test_examples(self):
        result = doctest.testmod(figures)
        assert result.attempted > 0 and result.failed == 0

    @pytest.mark.parametrize(
        "fit, counts, start",
        [
            (LinearFit(57.5, 2.1, 0.0, 0.0), [900] * 4, "biased"),  # the figure's releases
            (LinearFit(12.0, 0.4, 0.0, 0.0), [900] * 4, "biased"),  # 5 stderr, t(2) = 4.3
            (LinearFit(11.5, 0.4, 0.0, 0.0), [900] * 4, None),  # 3.75 stderr: inside
            (LinearFit(10.0, 0.1, 0.0, 0.0), [900, 900, 4, 900], "inconclusive: 4 events"),
            (LinearFit(10.0, float("nan"), 0.0, 0.0), [900] * 2, "inconclusive: a line through"),
        ],
    )
    def test_verdicts(self, fit, counts, start):
        note = figures.k_eff_note(fit, 10.0, counts)
        assert note is None if start is None else note.startswith(start)


def test_fig25_carries_the_note_on_the_biased_release_fit():
    fig = figures._fig25_rates(seed=0, cycles=300)
    text = "\n".join(t.get_text() for t in fig.axes[1].texts)
    plt.close(fig)
    assert "release k_eff biased" in text and "truth 10 N/m" in text
    assert "buildup" not in text  # build-ups give n k0 exactly
