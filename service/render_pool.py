"""Pictures and films drawn off the server, in processes of their own.

A render takes a core for up to minutes and, for a large figure, hundreds of MB. In the
server's process it would hold the interpreter against /health, keep its memory after, and
keep the server from exiting on SIGTERM. Here every render runs in one of a few spawned
processes (their address space capped, killed with the server), awaited on the event loop
without a thread: at most `queue` renders wait, more are refused at once (`Busy`, 503 with
Retry-After); a render past its time limit is killed and its process replaced; identical
requests in flight share one render.
"""

from __future__ import annotations

import asyncio
import multiprocessing
import os
from dataclasses import dataclass, field
from multiprocessing.connection import Connection
from pathlib import Path

from snoflo.storage.atomic import atomic_path

#: niceness of a render process (the worker processes run at 19)
RENDER_NICE = 10
#: the functions of snoflo.service.render a render process runs, by the name a request uses
TASKS = {"frame": "write_frame", "film": "film"}


class Busy(Exception):
    """Every render process is busy and the queue is full; try again after `retry_after` s."""

    def __init__(self, message: str, retry_after: int):
        super().__init__(message)
        self.retry_after = retry_after


class RenderFailed(Exception):
    """A render ended without its picture: the one-line cause, fit for a client."""


def _serve(conn: Connection, memory_bytes: int, parent: int) -> None:
    """A render process: runs (task, kwargs) from `conn` until the pipe closes."""
    import resource
    import signal

    from .worker import die_with_parent

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # a Ctrl-C is the server's to handle
    die_with_parent(parent)
    resource.setrlimit(resource.RLIMIT_AS, (memory_bytes, memory_bytes))
    os.nice(RENDER_NICE)  # the server's own requests first when the cores are busy
    from . import render

    while True:
        try:
            task, kwargs = conn.recv()
        except (EOFError, OSError):
            return
        try:
            getattr(render, TASKS[task])(**kwargs)
            conn.send(None)
        except MemoryError:
            conn.send(
                f"the picture needs more than the render limit of {memory_bytes / 2**20:.0f} MiB"
            )
        except (ValueError, IndexError, OSError) as err:  # what a snapshot file can say
            conn.send(" ".join(str(err).split()) or type(err).__name__)
        except Exception as err:  # a bug: one line for the client, never a traceback
            conn.send(f"internal error in the render ({type(err).__name__})")


class _Process:
    """One render process and its end of the pipe."""

    def __init__(self, memory_bytes: int):
        ctx = multiprocessing.get_context("spawn")  # the server's threads are not forked
        self.conn, child = ctx.Pipe()
        # one BLAS thread: a render draws, it does not multiply matrices
        env = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MPLBACKEND": "Agg"}
        saved = {k: os.environ.get(k) for k in env}
        os.environ.update(env)
        try:
            self.proc = ctx.Process(target=_serve, args=(child, memory_bytes, os.getpid()),
                                    name="snoflo-render", daemon=True)  # fmt: skip
            self.proc.start()
        finally:
            for k, v in saved.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v
        child.close()

    def kill(self) -> None:
        self.proc.kill()
        self.proc.join(timeout=5)
        self.conn.close()


@dataclass
class RenderPool:
    """`workers` render processes (started on first use), `queue` renders waiting at most,
    `timeout_seconds` per render, `memory_bytes` of address space per process."""

    workers: int = 1
    queue: int = 8
    timeout_seconds: float = 300.0
    memory_bytes: int = 2 * 2**30
    _idle: list[_Process] = field(default_factory=list)
    _slots: asyncio.Semaphore | None = None
    _admitted: int = 0
    _inflight: dict[str, asyncio.Future] = field(default_factory=dict)
    _closed: bool = False

    def start(self) -> None:
        """Take renders (again, after close)."""
        self._closed = False
        self._slots = None

    async def render(self, out: Path, task: str, **kwargs) -> None:
        """Write `out` by render `task` with `kwargs` (atomically: a partial file is never
        seen under its name). A request for an `out` in flight waits for that render
        instead of starting its own. Raises Busy, RenderFailed."""
        key = str(out)
        if key in self._inflight:
            return await asyncio.shield(self._inflight[key])
        if self._closed:
            raise Busy("the server is stopping", retry_after=5)
        if self._admitted >= self.workers + self.queue:
            waiting = self._admitted
            raise Busy(
                f"{waiting} pictures are being drawn or waiting; try again shortly",
                retry_after=max(1, round(waiting / self.workers)),
            )
        done: asyncio.Future = asyncio.get_running_loop().create_future()
        self._inflight[key] = done
        self._admitted += 1
        try:
            with atomic_path(out, suffix=Path(out).suffix) as tmp:  # a film's writer needs it
                await self._run(task, {**kwargs, "out": str(tmp)})
            done.set_result(None)
        except asyncio.CancelledError:
            done.cancel()
            raise
        except Exception as err:
            done.set_exception(err)
            done.exception()  # retrieved: no warning when nobody else waited on it
            raise
        finally:
            self._admitted -= 1
            del self._inflight[key]

    async def _run(self, task: str, kwargs: dict) -> None:
        if self._slots is None:
            self._slots = asyncio.Semaphore(self.workers)
        async with self._slots:
            proc = self._idle.pop() if self._idle else None
            if proc is None or not proc.proc.is_alive():  # one that died idle is replaced
                if proc is not None:
                    proc.kill()
                proc = _Process(self.memory_bytes)
            try:
                try:
                    proc.conn.send((task, kwargs))
                except OSError:
                    raise RenderFailed("the render process could not be reached") from None
                answer = await self._answer(proc)
            except BaseException:
                proc.kill()  # timed out, died, or the request went away mid-render
                raise
            self._idle.append(proc)
        if answer is not None:
            raise RenderFailed(answer)

    async def _answer(self, proc: _Process) -> str | None:
        loop = asyncio.get_running_loop()
        readable = loop.create_future()
        fd = proc.conn.fileno()

        def ready() -> None:
            if not readable.done():
                readable.set_result(None)

        loop.add_reader(fd, ready)
        try:
            await asyncio.wait_for(readable, self.timeout_seconds)
        except TimeoutError:
            raise RenderFailed(
                f"the picture took longer than the render limit of {self.timeout_seconds:g} s"
            ) from None
        finally:
            loop.remove_reader(fd)
        try:
            return proc.conn.recv()
        except (EOFError, OSError):
            code = proc.proc.exitcode
            raise RenderFailed(f"the render process died (exit code {code})") from None

    def close(self) -> None:
        """Kill every render process (a render in progress ends with RenderFailed)."""
        self._closed = True
        for proc in self._idle:
            proc.kill()
        self._idle.clear()
        for child in multiprocessing.active_children():
            if child.name == "snoflo-render":
                child.kill()
