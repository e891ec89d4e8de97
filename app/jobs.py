"""Work off the UI thread: opening files, building the motion database, rendering the
sequence, exporting. A Job runs a function in a worker thread (at a lower priority than
the UI, so the editor keeps drawing), reports progress, can be cancelled, and hands its
result back to the UI thread, which polls the jobs once a frame. No GL, no imgui."""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Callable

WORKER_NICE = 10  # the UI thread and the software rasteriser come first


class Cancelled(Exception):
    """Raised inside a job's function when the person cancelled it."""


def lower_priority() -> None:
    """This thread at WORKER_NICE (Linux: a thread has its own nice value)."""
    try:
        os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), WORKER_NICE)
    except (AttributeError, OSError):  # not Linux, or not allowed: run as we are
        pass


class Job:
    """`fn(job)` runs in a thread; it calls job.step(done, total, label) as it goes (which
    raises Cancelled once cancel() was asked for). When it ends, `on_done(result)` or
    `on_error(exception)` runs on the UI thread, from Jobs.poll()."""

    def __init__(self, name: str, fn: Callable, on_done: Callable | None = None, on_error: Callable | None = None):
        self.name = name
        self.fn = fn
        self.on_done = on_done
        self.on_error = on_error
        self.progress = 0.0
        self.label = ""
        self.started = time.monotonic()
        self._cancel = threading.Event()
        self._finished = threading.Event()
        self.result = None
        self.error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, name=f"seam-{name}", daemon=True)

    def start(self) -> Job:
        self._thread.start()
        return self

    def _run(self) -> None:
        lower_priority()
        try:
            self.result = self.fn(self)
        except BaseException as e:  # handed to the UI thread; never raised into the frame loop
            self.error = e
        finally:
            self.progress = 1.0
            self._finished.set()

    def step(self, done: float, total: float = 1.0, label: str = "") -> None:
        if self._cancel.is_set():
            raise Cancelled(self.name)
        self.progress = float(done) / total if total else 0.0
        if label:
            self.label = label

    def cancel(self) -> None:
        self._cancel.set()

    @property
    def cancelled(self) -> bool:
        return self._cancel.is_set()

    @property
    def finished(self) -> bool:
        return self._finished.is_set()

    def wait(self, timeout: float | None = None) -> bool:
        return self._finished.wait(timeout)


class Jobs:
    """The running jobs. poll() (once a frame, on the UI thread) hands finished ones back."""

    def __init__(self):
        self.running: list[Job] = []

    def start(self, name: str, fn: Callable, on_done=None, on_error=None) -> Job:
        job = Job(name, fn, on_done, on_error).start()
        self.running.append(job)
        return job

    def poll(self) -> None:
        done = [j for j in self.running if j.finished]
        if not done:
            return
        self.running = [j for j in self.running if not j.finished]
        for j in done:
            if j.error is None:
                if j.on_done is not None:
                    j.on_done(j.result)
            elif j.on_error is not None:
                j.on_error(j.error)

    def busy(self, name: str | None = None) -> bool:
        return any(name is None or j.name == name for j in self.running)

    def wait_all(self, timeout: float = 60.0) -> None:
        """Block until every job has finished and been handed back (scripts, tests)."""
        end = time.monotonic() + timeout
        while self.running and time.monotonic() < end:
            for j in list(self.running):
                j.wait(max(0.0, end - time.monotonic()))
            self.poll()
