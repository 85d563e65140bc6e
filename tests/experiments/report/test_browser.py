"""Open the report in a real headless Chromium (Debian's ``chromium``) and check the page.

The browser loads ``index.html`` from disk, runs the page's check script and dumps the DOM:
every image must have decoded (``data-images = n/n``), every link must point at a file of the
report (or an anchor of the page) and the comparison table must be there.  A screenshot
checks that the page renders at all.  No network is touched: the page has none, and the flags
below keep Chromium from phoning home (without them it stalls on connections here).
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlparse

import pytest

BROWSERS = ("chromium", "chromium-browser", "google-chrome")
FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--hide-scrollbars",
]


def browser() -> str:
    for name in BROWSERS:
        path = shutil.which(name)
        if path:
            return path
    if os.environ.get("DRAGCELL_REQUIRE_BROWSER"):
        pytest.fail("DRAGCELL_REQUIRE_BROWSER is set (as in .ci/run) but no Chromium is on PATH")
    pytest.skip(
        "no Chromium found (looked for chromium, chromium-browser, google-chrome on "
        "PATH); install Debian's 'chromium' package -- .ci/run does"
    )


def run_browser(exe: str, profile: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [exe, *FLAGS, f"--user-data-dir={profile}", *args],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )


class Links(HTMLParser):
    def __init__(self):
        super().__init__()
        self.hrefs, self.srcs, self.ids = [], [], set()

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if "id" in attrs:
            self.ids.add(attrs["id"])
        if tag == "a" and "href" in attrs:
            self.hrefs.append(attrs["href"])
        if tag == "img":
            self.srcs.append(attrs.get("src"))


class TestReportInBrowser:
    def test_images_load_links_resolve_and_the_table_is_there(self, synthetic_report, tmp_path):
        exe = browser()
        done = run_browser(
            exe,
            tmp_path / "profile",
            "--virtual-time-budget=5000",
            "--dump-dom",
            synthetic_report.as_uri(),
        )
        dom = done.stdout
        assert done.returncode == 0 and "<body" in dom, done.stderr[-2000:]
        parser = Links()
        parser.feed(dom)
        loaded = re.search(r'<body[^>]*data-images="(\d+)/(\d+)"', dom)
        assert loaded, "the page's check script did not run"
        assert int(loaded[2]) == len(parser.srcs) >= 17
        assert loaded[1] == loaded[2], f"only {loaded[1]} of {loaded[2]} images decoded"
        assert 'class="broken"' not in dom
        root = synthetic_report.parent
        for href in parser.hrefs:
            url = urlparse(href)
            assert url.scheme in ("", "file"), f"link leaves the report: {href}"
            if url.path:
                assert (root / unquote(url.path)).is_file(), f"broken link {href}"
            if url.fragment:
                assert url.fragment in parser.ids, f"broken anchor {href}"
        table = dom[dom.index('id="comparison-table"') :]
        assert table.count("<tr>") >= 12  # header + 11 claims
        assert "γ_c" in table and "agree" in table

    def test_the_page_renders(self, synthetic_report, tmp_path):
        exe = browser()
        shot = tmp_path / "page.png"
        done = run_browser(
            exe,
            tmp_path / "profile",
            "--window-size=1200,2000",
            f"--screenshot={shot}",
            synthetic_report.as_uri(),
        )
        assert done.returncode == 0 and shot.exists(), done.stderr[-2000:]
        from matplotlib.image import imread

        pixels = imread(shot)
        assert pixels.shape[:2] == (2000, 1200)
        assert pixels[..., :3].std() > 0.05  # not a blank page
