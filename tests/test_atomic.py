"""Atomic file output."""

import os

import pytest

from sole_fem.atomic import atomic_path, save_figure, write_text


def test_write_text_replaces_and_leaves_no_temporary(tmp_path):
    target = tmp_path / "sub" / "a.json"
    write_text(target, "one")
    write_text(target, "two")
    assert target.read_text() == "two"
    assert os.listdir(target.parent) == ["a.json"]
    assert oct(target.stat().st_mode & 0o777) != oct(0o600)  # an ordinary file, not mkstemp's


def test_failed_write_keeps_the_old_file_and_removes_the_temporary(tmp_path):
    target = tmp_path / "a.txt"
    write_text(target, "old")
    with pytest.raises(RuntimeError):
        with atomic_path(target) as tmp:
            with open(tmp, "w") as fh:
                fh.write("half")
            raise RuntimeError("writer died")
    assert target.read_text() == "old"
    assert os.listdir(tmp_path) == ["a.txt"]


def test_save_figure_keeps_the_extension_for_the_format(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    path = save_figure(fig, tmp_path / "f.png", dpi=50)
    plt.close(fig)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_output_paths_are_checked_before_any_work(tmp_path):
    from sole_fem.atomic import check_output_dir, check_output_file
    from sole_fem.errors import InputError

    assert check_output_dir(tmp_path / "new" / "dir") == tmp_path / "new" / "dir"
    assert (tmp_path / "new" / "dir").is_dir() and os.listdir(tmp_path / "new" / "dir") == []  # no probe left
    (tmp_path / "file").write_text("x")
    for bad, word in (
        ("", "--out is empty"),
        (tmp_path / "file", "is an existing file"),
        (tmp_path / "file" / "x", r"cannot be created or written \(Not a directory\)"),
        ("/proc/softsole-nope", "cannot be created or written"),
    ):
        with pytest.raises(InputError, match=word):
            check_output_dir(bad)
    assert check_output_file(tmp_path / "a" / "sole.json") == tmp_path / "a" / "sole.json"
    with pytest.raises(InputError, match="is a folder"):
        check_output_file(tmp_path / "a")
    with pytest.raises(InputError, match="--model is empty"):
        check_output_file(" ", what="--model")


def test_writes_never_touch_the_umask_and_are_fsynced(tmp_path, monkeypatch):
    """The umask is process-wide: reading it by setting it (os.umask(0), then back)
    races with a thread creating files meanwhile, so the writers must not call it."""
    from sole_fem.atomic import atomic_open

    umask = os.umask(0o022)
    os.umask(umask)

    def no_umask(*_):
        raise AssertionError("os.umask called")

    synced = []
    real_fsync = os.fsync
    monkeypatch.setattr(os, "umask", no_umask)
    monkeypatch.setattr(os, "fsync", lambda fd: (synced.append(fd), real_fsync(fd)))
    a = write_text(tmp_path / "a.txt", "text")
    with atomic_open(tmp_path / "b.bin", "wb") as fh:
        fh.write(b"\x00\x01")
    assert a.read_text() == "text" and (tmp_path / "b.bin").read_bytes() == b"\x00\x01"
    assert len(synced) == 2
    for name in ("a.txt", "b.bin"):
        assert ((tmp_path / name).stat().st_mode & 0o777) == (0o666 & ~umask)
    assert sorted(os.listdir(tmp_path)) == ["a.txt", "b.bin"]


def test_save_figure_closes_the_figure_even_when_saving_fails(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, _ = plt.subplots()
    save_figure(fig, tmp_path / "a.png", dpi=30)
    assert not plt.fignum_exists(fig.number)
    fig, _ = plt.subplots()
    with pytest.raises(ValueError):
        save_figure(fig, tmp_path / "b.png", format="no-such-format")
    assert not plt.fignum_exists(fig.number) and os.listdir(tmp_path) == ["a.png"]
    fig, _ = plt.subplots()
    save_figure(fig, tmp_path / "c.png", close=False, dpi=30)
    assert plt.fignum_exists(fig.number)
    plt.close(fig)
