"""The image's install steps replayed in a fresh virtual environment, in the background.

The replay (a venv, the pip install, `snoflo warmup` compiling every kernel into its own
Numba cache) takes about ten minutes of one core and shares nothing with the test session:
tests/conftest.py starts it as soon as the session has collected its test, so that it runs
beside the other tests, and tests/test_container.py waits for it and checks what it left.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: what the Dockerfile copies into the image, nothing else
COPIED = ("pyproject.toml", "README.md", "solver", "storage", "service", "docker")
#: the test that checks the replay, as its node id ends wherever pytest was started
TEST_ID = "test_container.py::test_install_steps_replayed_in_a_fresh_venv"


@dataclass
class Replay:
    """A running (or finished) replay: its folders, environment and process."""

    root: Path
    venv: Path
    cache: Path
    env: dict
    process: subprocess.Popen

    def wait(self, timeout: float) -> tuple[int, str, str]:
        """(exit status, stdout, stderr) once the install has ended."""
        self.process.wait(timeout=timeout)
        out = (self.root / "stdout").read_text()
        err = (self.root / "stderr").read_text()
        return self.process.returncode, out, err

    def remove(self) -> None:
        """Kill the install if it still runs (its shell, pip, the warm-up: one process
        group) and remove its folders."""
        if self.process.poll() is None:
            os.killpg(self.process.pid, signal.SIGKILL)
            self.process.wait()
        shutil.rmtree(self.root, ignore_errors=True)


_started: Replay | None = None


def start() -> Replay:
    """The session's replay, started now if it was not yet."""
    global _started
    if _started is not None:
        return _started
    root = Path(tempfile.mkdtemp(prefix="snoflo-install-replay-"))
    src = root / "src"
    src.mkdir()
    for item in COPIED:
        path = ROOT / item
        (shutil.copytree if path.is_dir() else shutil.copy)(path, src / item)
    cache = root / "numba-cache"
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache), "PIP_DISABLE_PIP_VERSION_CHECK": "1"}
    env.pop("PYTHONPATH", None)
    venv = root / "venv"
    with open(root / "stdout", "w") as out, open(root / "stderr", "w") as err:
        process = subprocess.Popen(
            ["sh", str(src / "docker/install.sh"), str(venv), str(src)],
            env=env,
            stdout=out,
            stderr=err,
            cwd=root,
            start_new_session=True,
        )
    _started = Replay(root, venv, cache, env, process)
    return _started


def stop() -> None:
    """End and remove the session's replay, if one was started."""
    global _started
    if _started is not None:
        _started.remove()
        _started = None
