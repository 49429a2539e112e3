"""Safe file writing: no partial file, no temporary left, and a group's files all or none."""

from __future__ import annotations

import pytest

from kernel.core.files import PREVIOUS_SUFFIX, TEMPORARY_SUFFIX, ExportError, all_or_none, atomic_write


def _failing_writer(path):
    path.write_bytes(b"partial")
    raise RuntimeError("disk full")


def test_failed_export_leaves_no_file_and_keeps_the_old_one(tmp_path):
    target = tmp_path / "part.step"
    with pytest.raises(ExportError, match="disk full"):
        atomic_write(target, _failing_writer)
    assert list(tmp_path.iterdir()) == []
    target.write_text("old")
    with pytest.raises(ExportError):
        atomic_write(target, _failing_writer)
    assert target.read_text() == "old"
    assert list(tmp_path.iterdir()) == [target]


def test_writer_that_reports_failure_leaves_nothing(tmp_path):
    with pytest.raises(ExportError, match="produced nothing"):
        atomic_write(tmp_path / "part.stl", lambda path: False)
    assert list(tmp_path.iterdir()) == []


def test_written_files_get_the_usual_permissions(tmp_path):
    import os

    mask = os.umask(0o022)
    try:
        path = atomic_write(tmp_path / "part.txt", lambda temporary: temporary.write_text("x"))
    finally:
        os.umask(mask)
    assert path.stat().st_mode & 0o777 == 0o644


def test_an_interrupted_writer_leaves_no_temporary(tmp_path):
    def interrupted(path):
        path.write_bytes(b"partial")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        atomic_write(tmp_path / "part.stl", interrupted)
    assert list(tmp_path.iterdir()) == []


def test_temporaries_never_look_like_output(tmp_path):
    seen = []
    atomic_write(tmp_path / "part.stl", lambda temporary: seen.append(temporary) or temporary.write_text("x"))
    assert seen[0].name.startswith(".part.stl.") and seen[0].name.endswith(TEMPORARY_SUFFIX)
    assert seen[0].parent == tmp_path and not seen[0].exists()


@pytest.mark.parametrize("failure", [RuntimeError("disk full"), KeyboardInterrupt()])
def test_a_failed_group_leaves_none_of_its_files_nor_the_folder_it_made(tmp_path, failure):
    folder = tmp_path / "out"
    with pytest.raises(type(failure)):
        with all_or_none([folder]):
            atomic_write(folder / "half_1.stl", lambda temporary: temporary.write_text("one"))
            with all_or_none():
                atomic_write(folder / "half_2.stl", lambda temporary: temporary.write_text("two"))
            raise failure
    assert list(tmp_path.iterdir()) == []


def test_a_finished_group_keeps_its_files_in_order(tmp_path):
    with all_or_none([tmp_path / "out"]) as written:
        for name in ("b.json", "a.png"):
            atomic_write(tmp_path / "out" / name, lambda temporary: temporary.write_text(name))
    assert written == [tmp_path / "out" / "b.json", tmp_path / "out" / "a.png"]
    assert sorted(path.name for path in (tmp_path / "out").iterdir()) == ["a.png", "b.json"]


@pytest.mark.parametrize("failure", [RuntimeError("disk full"), KeyboardInterrupt()])
def test_a_failed_group_puts_back_the_files_it_replaced(tmp_path, failure):
    """--force replaces files one by one: a later failure restores the earlier ones, byte for byte."""
    (tmp_path / "report.json").write_text("the earlier report")
    with pytest.raises(type(failure)):
        with all_or_none():
            atomic_write(tmp_path / "report.json", lambda temporary: temporary.write_text("the new report"))
            atomic_write(tmp_path / "picture.png", lambda temporary: temporary.write_text("new"))
            raise failure
    assert sorted(path.name for path in tmp_path.iterdir()) == ["report.json"]
    assert (tmp_path / "report.json").read_text() == "the earlier report"


def test_a_finished_group_drops_the_copies_of_the_files_it_replaced(tmp_path):
    (tmp_path / "report.json").write_text("the earlier report")
    with all_or_none():
        atomic_write(tmp_path / "report.json", lambda temporary: temporary.write_text("the new report"))
        assert any(path.name.endswith(PREVIOUS_SUFFIX) for path in tmp_path.iterdir())  # kept while the group runs
    assert [path.name for path in tmp_path.iterdir()] == ["report.json"]
    assert (tmp_path / "report.json").read_text() == "the new report"
