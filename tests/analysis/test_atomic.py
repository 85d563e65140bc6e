"""Committing files whole: a reader sees the old version or the new one, never a torn one."""

import os

import pytest

from analysis.atomic import MANIFEST, BusyError, replacing, replacing_dir, run_lock, write_atomic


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


class TestRunLock:
    def test_a_second_writer_of_a_held_name_is_refused_and_the_lock_leaves_nothing(self, tmp_path):
        out = tmp_path / "x.h5"
        lock = run_lock(out)
        with pytest.raises(
            BusyError, match=f"x.h5: being written by another process .pid {os.getpid()}"
        ):
            run_lock(out)
        with pytest.raises(BusyError), replacing(out):
            pass
        lock.close()
        assert os.listdir(tmp_path) == []


class TestReplacingDir:
    def test_an_earlier_output_is_replaced_only_with_force_and_a_users_file_is_kept(self, tmp_path):
        out = tmp_path / "report"
        with replacing_dir(out) as tmp:
            (tmp / "stale.png").write_text("old")
        (out / "notes.txt").write_text("mine")  # a user's file in the folder
        with pytest.raises(ValueError, match="holds earlier output; add --force"):
            with replacing_dir(out) as tmp:
                raise AssertionError("refused before any work")
        with replacing_dir(out, force=True) as tmp:
            (tmp / "index.html").write_text("new")
        assert sorted(os.listdir(out)) == [MANIFEST, "index.html", "notes.txt"]
        assert (out / "notes.txt").read_text() == "mine" and _leftovers(tmp_path) == []

    def test_an_edited_file_is_replaced_with_a_warning_naming_it(self, tmp_path):
        out = tmp_path / "results"
        for force in (False, True):  # the second run replaces its own, unedited file silently
            with replacing_dir(out, force=force) as tmp:
                (tmp / "results.md").write_text("generated")
        (out / "results.md").write_text("generated, and my edit")
        with pytest.warns(UserWarning, match="results.md: edited since it was written"):
            with replacing_dir(out, force=True) as tmp:
                (tmp / "results.md").write_text("generated again")
        assert (out / "results.md").read_text() == "generated again"
        assert _leftovers(tmp_path) == []

    def test_an_older_folder_without_manifest_keeps_what_is_not_rewritten(self, tmp_path):
        out = tmp_path / "report"
        out.mkdir()
        (out / "index.html").write_text("old")
        (out / "notes.txt").write_text("mine")
        with replacing_dir(out, force=True) as tmp:
            (tmp / "index.html").write_text("new")
        assert (out / "index.html").read_text() == "new"
        assert (out / "notes.txt").read_text() == "mine"

    def test_failure_keeps_the_old_directory(self, tmp_path):
        out = tmp_path / "report"
        out.mkdir()
        (out / "index.html").write_text("old")
        with pytest.raises(Boom), replacing_dir(out, force=True) as tmp:
            (tmp / "index.html").write_text("half")
            raise Boom
        assert (out / "index.html").read_text() == "old" and _leftovers(tmp_path) == []

    def test_creates_a_missing_parent(self, tmp_path):
        with replacing_dir(tmp_path / "a" / "b") as tmp:
            (tmp / "x").write_text("1")
        assert (tmp_path / "a" / "b" / "x").read_text() == "1"
