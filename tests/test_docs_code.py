"""The Python code of the tutorial and the API page runs, block after block, as printed."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

DOCS = Path(__file__).resolve().parents[1] / "docs"


def run_page(page: str) -> dict:
    """Execute every ```python block of ``docs/page`` in order, in one namespace."""
    blocks = re.findall(r"```python\n(.*?)```", (DOCS / page).read_text(), flags=re.S)
    assert blocks, page
    namespace: dict = {"__name__": "__docs__"}
    for k, block in enumerate(blocks):
        try:
            exec(compile(block, f"{page}[{k}]", "exec"), namespace)
        except Exception as exc:  # name the block that broke
            raise AssertionError(f"{page}, code block {k + 1}: {exc!r}\n{block}") from exc
    return namespace


@pytest.mark.filterwarnings("ignore:default spectral band")
def test_the_tutorial_runs_and_draws_its_figures(tmp_path, monkeypatch):
    from matplotlib.image import imread

    monkeypatch.chdir(tmp_path)  # outside the clone: shipped scenes by name, nothing relative
    ns = run_page("tutorial.md")
    assert imread("tiny_sheet.png").shape[:2] == (608, 1120)  # 14 x 7.6 in at 80 dpi
    assert Path("tiny_spectrum.png").stat().st_size > 5000
    assert ns["ds"].force.dims == ("time",) and ns["df"].index.name == "time"
    # one series, three views: the summary's samples are the series' after the start-up
    assert ns["s"].n_samples + ns["s"].transient_samples == ns["ds"].sizes["time"]


def test_the_api_page_runs(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    run_page("api.md")


@pytest.mark.filterwarnings("ignore:default spectral band")
def test_the_readmes_python_section_runs(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    readme = (DOCS.parent / "README.md").read_text()
    section = readme.split("## From Python\n", 1)[1].split("\n## ", 1)[0]
    (block,) = re.findall(r"```python\n(.*?)```", section, flags=re.S)
    namespace: dict = {"__name__": "__docs__"}
    exec(compile(block, "README.md[From Python]", "exec"), namespace)
    assert Path("tiny_sheet.png").exists() and namespace["ds"].force.attrs["units"] == "N"
    assert "docs/api.md" in section and "docs/tutorial.md" in section
