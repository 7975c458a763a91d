"""Where a call's CPU work runs, and how long work stops when it should.

The server is a ``grpc.aio`` server: calls are coroutines on one event loop, so an idle
stream costs no thread. Small work (a SolveFrame, a chunk of at most
``inline_frames`` frames) runs on the loop itself, which is faster than a hand-over to
a thread; larger work runs on a small pool of solver threads (the kernels release the
GIL), so the loop keeps answering health checks and quick calls meanwhile.

Long work is cut in chunks and checks a :class:`Stop` between them: the client's
deadline, the call's cancellation (client cancel, or the server cancelling at the end
of its shutdown grace) and the server's own stop.
"""

from __future__ import annotations

import asyncio
import threading
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import TypeVar

from armpose.service.status import Cancelled, DeadlineExceeded

T = TypeVar("T")


class Stop:
    """The conditions under which one call's work must end (thread-safe to check).

    Args:
        time_remaining_s: the client's deadline as seconds from now (None: no deadline).
        stopping: the server's stop event (set after the shutdown grace).
    """

    def __init__(self, time_remaining_s: float | None, stopping: threading.Event | None = None) -> None:
        self.deadline = None if time_remaining_s is None else time.monotonic() + time_remaining_s
        self.cancelled = threading.Event()
        self.stopping = stopping

    def check(self, frames_done: int = 0) -> None:
        """Raise :class:`DeadlineExceeded` or :class:`Cancelled` when the work must end."""
        if self.cancelled.is_set() or (self.stopping is not None and self.stopping.is_set()):
            raise Cancelled(f"cancelled after {frames_done} frame(s)")
        if self.deadline is not None and time.monotonic() >= self.deadline:
            raise DeadlineExceeded(f"deadline exceeded after {frames_done} frame(s)")


class Worker:
    """Runs work inline or on ``threads`` solver threads.

    Args:
        threads: solver threads (work larger than ``inline_frames`` queues for them; the
            number of such calls is bounded by the concurrency limits).
        inline_frames: most frames of work run on the event loop.
    """

    def __init__(self, threads: int = 2, inline_frames: int = 256) -> None:
        self.inline_frames = inline_frames
        self.pool = ThreadPoolExecutor(max_workers=max(1, threads), thread_name_prefix="armpose-solve")
        self.stopping = threading.Event()

    def stop_for(self, context) -> Stop:
        """A :class:`Stop` for a call from its gRPC context."""
        return Stop(context.time_remaining(), self.stopping)

    async def run(self, frames: int, stop: Stop, fn: Callable[..., T], *args) -> T:
        """``fn(*args)`` inline (``frames`` <= ``inline_frames``) or on a solver thread;
        a cancelled caller sets ``stop.cancelled`` so that the thread's checks end it."""
        if frames <= self.inline_frames:
            return fn(*args)
        future = asyncio.get_running_loop().run_in_executor(self.pool, fn, *args)
        try:
            return await future
        except asyncio.CancelledError:
            stop.cancelled.set()
            raise

    def close(self) -> None:
        """Stop every running work at its next check; free the threads."""
        self.stopping.set()
        self.pool.shutdown(wait=False, cancel_futures=True)
