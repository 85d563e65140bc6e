"""The page's family-wise rule: Holm over the rows that carry a p-value."""

import math

from experiments.comparison.verdicts import Row, Verdict
from experiments.results.page import family_text


def row(q, verdict, p, null="h0"):
    return Row(q, "paper", "dem", Verdict(verdict), "note", p, null)


class TestFamily:
    def test_holm_decides_which_verdicts_stand(self):
        # m = 4 tests, p = 0.001, 0.02, 0.04, 0.5.  Holm: 4 x 0.001 = 0.004 (stands);
        # 3 x 0.02 = 0.06 > 0.05, so the second verdict falls, and every later one with it.
        rows = [
            row("a", "disagree", 0.001),
            row("b", "agree", 0.02),
            row("c", "disagree", 0.04),
            row("d", "inconclusive", 0.5, ""),
            Row("e", "paper", "dem", Verdict.INCONCLUSIVE, "AICc ranking"),
        ]
        text = family_text(rows)
        lines = {
            ln.split(" | ")[0].lstrip("| "): ln for ln in text.splitlines() if ln.startswith("| ")
        }
        assert "| 0.001 | 0.004 | stands |" in lines["a"]
        assert "| 0.02 | 0.06 | **inconclusive under Holm** |" in lines["b"]
        assert "| 0.04 | 0.08 | **inconclusive under Holm** |" in lines["c"]
        assert "inconclusive (rejects nothing)" in lines["d"]
        assert "4 rows are tests" in text and "2 of them fall" in text
        assert text.endswith("nothing measured): e.")

    def test_no_tests(self):
        assert "no family" in family_text([Row("e", "p", "d", Verdict.AGREE, "n", math.nan)])
