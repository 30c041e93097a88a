"""Atomic file output: a file appears complete, with the user's permissions, or not at all.

The one atomic-write helper of the project (``potcal.io`` builds on it).  A file is written under a
temporary name beside its target, given the permissions a plain ``open`` would give it (0666 less the
umask; ``tempfile.mkstemp`` alone would leave it 0600), flushed to disk (fsync), renamed onto the target
and the folder's entry flushed too, so that after a crash or a kill the target is either the old file
or the new one, never a part of one.
"""
from __future__ import annotations

import os
import tempfile
from contextlib import contextmanager
from pathlib import Path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def fsync_path(path) -> None:
    """Flush a file's (or a folder's entries') data to disk."""
    flags = os.O_RDONLY | (os.O_DIRECTORY if os.path.isdir(path) else 0)
    try:
        fd = os.open(path, flags)
    except OSError:
        return            # e.g. a folder that cannot be opened on this platform: nothing to flush
    try:
        os.fsync(fd)
    except OSError:
        pass              # file systems without fsync on folders
    finally:
        os.close(fd)


def publish(tmp, path) -> None:
    """Give ``tmp`` the user's permissions, flush it and rename it onto ``path``."""
    os.chmod(tmp, 0o666 & ~_umask())
    fsync_path(tmp)
    os.replace(tmp, path)
    fsync_path(Path(path).parent)


@contextmanager
def atomic_path(path):
    """Yield a temporary path beside ``path``; on success it is published onto ``path``.

    On an exception the temporary file is removed and ``path`` is left untouched.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp" + path.suffix, dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        publish(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def write_text(path, text: str) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(text)
