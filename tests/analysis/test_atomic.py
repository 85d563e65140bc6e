"""Committing files whole: a reader sees the old version or the new one, never a torn one."""

import os

import pytest

from analysis.atomic import replacing, replacing_dir, write_atomic


class Boom(Exception):
    pass


def _leftovers(directory) -> list[str]:
    return sorted(n for n in os.listdir(directory) if n.startswith("."))


class TestWriteAtomic:
    def test_new_content_and_the_mode_open_would_give(self, tmp_path):
        path = write_atomic(tmp_path / "a.txt", "new")
        umask = os.umask(0)
        os.umask(umask)
        assert path.read_text() == "new" and (path.stat().st_mode & 0o777) == 0o666 & ~umask
        assert _leftovers(tmp_path) == []


class TestReplacing:
    def test_success_replaces(self, tmp_path):
        out = tmp_path / "img.png"
        out.write_text("old")
        with replacing(out) as tmp:
            assert tmp.parent == out.parent and tmp != out
            tmp.write_text("new")
            assert out.read_text() == "old"  # not visible before the block ends
        assert out.read_text() == "new" and _leftovers(tmp_path) == []

    def test_failure_keeps_the_old_file_and_removes_the_part(self, tmp_path):
        out = tmp_path / "img.png"
        out.write_text("old")
        with pytest.raises(Boom), replacing(out) as tmp:
            tmp.write_text("half")
            raise Boom
        assert out.read_text() == "old" and _leftovers(tmp_path) == []


class TestReplacingDir:
    def test_success_swaps_the_whole_directory(self, tmp_path):
        out = tmp_path / "report"
        out.mkdir()
        (out / "stale.png").write_text("old")
        with replacing_dir(out) as tmp:
            (tmp / "index.html").write_text("new")
        assert sorted(os.listdir(out)) == ["index.html"] and _leftovers(tmp_path) == []

    def test_failure_keeps_the_old_directory(self, tmp_path):
        out = tmp_path / "report"
        out.mkdir()
        (out / "index.html").write_text("old")
        with pytest.raises(Boom), replacing_dir(out) as tmp:
            (tmp / "index.html").write_text("half")
            raise Boom
        assert (out / "index.html").read_text() == "old" and _leftovers(tmp_path) == []

    def test_creates_a_missing_parent(self, tmp_path):
        with replacing_dir(tmp_path / "a" / "b") as tmp:
            (tmp / "x").write_text("1")
        assert (tmp_path / "a" / "b" / "x").read_text() == "1"
