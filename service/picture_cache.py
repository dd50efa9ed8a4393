"""The rendered pictures and films of all runs, kept up to a total size.

Each run's pictures sit in its directory's pictures/ folder, named by everything that drew
them. Past `cap_bytes` in all, the least recently served are removed first; the sizes and
last uses are held in memory, read from the folders once at the first use.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

PICTURES = "pictures"


class PictureCache:
    """Pictures under `runs_dir`/<run>/pictures/, at most `cap_bytes` together."""

    def __init__(self, runs_dir: Path, cap_bytes: int):
        self.runs_dir = Path(runs_dir)
        self.cap_bytes = cap_bytes
        self._files: dict[Path, tuple[float, int]] | None = None  # path: (last use, bytes)

    def _index(self) -> dict[Path, tuple[float, int]]:
        if self._files is None:
            self._files = {}
            for path in self.runs_dir.glob(f"*/{PICTURES}/*"):
                if not path.name.startswith("."):  # a partial file of a render cut short
                    st = path.stat()
                    self._files[path] = (st.st_mtime, st.st_size)
        return self._files

    @staticmethod
    def path(run_dir: Path, name: str) -> Path:
        """Where picture `name` of the run in `run_dir` is kept (its folder made)."""
        folder = Path(run_dir) / PICTURES
        folder.mkdir(exist_ok=True)
        return folder / name

    def hit(self, path: Path) -> bool:
        """Whether `path` is cached; if so it counts as used now."""
        files = self._index()
        if not path.exists():
            files.pop(path, None)
            return False
        now = time.time()
        os.utime(path, (now, now))
        files[path] = (now, path.stat().st_size)
        return True

    def added(self, path: Path, replaces: str | None = None) -> None:
        """Count the picture just written at `path`; with `replaces` (a glob in its folder),
        drop the older pictures it supersedes; then evict down to the cap, `path` last."""
        files = self._index()
        if replaces is not None:
            for old in path.parent.glob(replaces):
                if old != path:
                    self._remove(old)
        files[path] = (time.time(), path.stat().st_size)
        total = sum(size for _, size in files.values())
        for old, (_, size) in sorted(files.items(), key=lambda item: item[1][0]):
            if total <= self.cap_bytes or old == path:
                break
            self._remove(old)
            total -= size

    def _remove(self, path: Path) -> None:
        path.unlink(missing_ok=True)
        self._index().pop(path, None)
