"""dem.atomic: a file appears complete, with the user's permissions, or not at all (issue 38: its mutation run)."""
import os
import stat

import pytest

from dem import atomic


@pytest.fixture
def umask_022():
    old = os.umask(0o022)
    yield
    os.umask(old)


def test_atomic_path_publishes_with_plain_permissions(tmp_path, umask_022):
    target = tmp_path / "new" / "deeper" / "out.csv"
    with atomic.atomic_path(target) as tmp:
        assert tmp.parent == target.parent and tmp.name.startswith(".out.csv.") and tmp.name.endswith(".tmp.csv")
        assert not target.exists()
        tmp.write_text("a,b\n")
    assert target.read_text() == "a,b\n"
    assert stat.S_IMODE(target.stat().st_mode) == 0o644                # 0666 less the umask, not mkstemp's 0600
    assert [p.name for p in target.parent.iterdir()] == ["out.csv"]
    assert os.umask(0o022) == 0o022                                   # the umask read back unchanged


def test_a_failed_write_leaves_the_old_file(tmp_path):
    target = tmp_path / "t.txt"
    target.write_text("old")
    with pytest.raises(RuntimeError, match="boom"):
        with atomic.atomic_path(target) as tmp:
            tmp.write_text("half")
            raise RuntimeError("boom")
    assert target.read_text() == "old" and [p.name for p in tmp_path.iterdir()] == ["t.txt"]
    # the temporary file already gone (the step removed it itself): no second error
    with pytest.raises(KeyboardInterrupt):
        with atomic.atomic_path(target) as tmp:
            os.unlink(tmp)
            raise KeyboardInterrupt
    assert target.read_text() == "old"


def test_write_text_and_publish(tmp_path, umask_022):
    atomic.write_text(tmp_path / "w.txt", "hello")
    assert (tmp_path / "w.txt").read_text() == "hello"
    src = tmp_path / "src.tmp"
    src.write_text("x")
    os.chmod(src, 0o600)
    atomic.publish(src, tmp_path / "dst.txt")
    assert not src.exists() and (tmp_path / "dst.txt").read_text() == "x"
    assert stat.S_IMODE((tmp_path / "dst.txt").stat().st_mode) == 0o644
    os.umask(0o077)
    atomic.write_text(tmp_path / "private.txt", "p")
    assert stat.S_IMODE((tmp_path / "private.txt").stat().st_mode) == 0o600


def test_fsync_path_on_files_folders_and_what_cannot_be_opened(tmp_path, monkeypatch):
    (tmp_path / "f").write_text("x")
    calls = []
    real_open = os.open

    def spy(path, flags, *a):
        calls.append((str(path), flags))
        return real_open(path, flags, *a)
    monkeypatch.setattr(os, "open", spy)
    atomic.fsync_path(tmp_path / "f")
    atomic.fsync_path(tmp_path)
    assert calls == [(str(tmp_path / "f"), os.O_RDONLY), (str(tmp_path), os.O_RDONLY | os.O_DIRECTORY)]
    assert atomic.fsync_path(tmp_path / "missing") is None            # cannot be opened: nothing to flush

    def no_fsync(fd):
        raise OSError("not supported")
    monkeypatch.setattr(os, "fsync", no_fsync)
    closed = []
    real_close = os.close
    monkeypatch.setattr(os, "close", lambda fd: (closed.append(fd), real_close(fd)))
    atomic.fsync_path(tmp_path)                                       # a file system without fsync on folders
    assert len(closed) == 1
