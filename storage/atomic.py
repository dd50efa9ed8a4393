"""Writing a file so that a crash leaves either the old version or the new one, whole."""

from __future__ import annotations

import os
import uuid
from contextlib import contextmanager
from pathlib import Path


def fsync_path(path: Path) -> None:
    """Flush a file's (or a directory's) data and metadata to the disk."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def fsync_dir(path: Path) -> None:
    """Make a rename inside `path` durable."""
    fsync_path(path)


@contextmanager
def atomic_path(final: Path, suffix: str = ""):
    """A temporary path beside `final` (ending in `suffix`) to write; on success it is
    fsynced, renamed onto `final` and the directory fsynced; on any failure it is removed."""
    final = Path(final)
    tmp = final.with_name(f".{final.name}.{uuid.uuid4().hex}.partial{suffix}")
    try:
        yield tmp
        fsync_path(tmp)
        os.replace(tmp, final)
        fsync_dir(final.parent)
    finally:
        if tmp.exists():
            tmp.unlink()
