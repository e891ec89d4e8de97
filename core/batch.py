"""Work on many files at once: here, in worker processes, or on a Dask cluster.

`run()` calls `task(*args)` for every job and yields each job's outcome as it finishes.
The work runs in this process (one worker), in a pool of worker processes, or on the Dask
cluster at an address. A job's arguments are made when it is handed out (a file's bytes,
read then), and results come back to the caller: the workers read no file and write none,
so a cluster's workers need no shared folder, and the same arguments give the same result
whatever ran them. A job that raises is an outcome with its error; the others go on. A
worker process that dies takes the jobs it was running with it: those are run again one
at a time in a fresh pool, and only the one that kills a worker on its own fails.

Nothing of Dask is imported unless an address is given (`dask.distributed`, the optional
`dask` extra).
"""

from __future__ import annotations

import multiprocessing
import os
import signal
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from typing import Any

Args = Callable[[int], tuple]
CONNECT_TIMEOUT = "10s"  # to reach a Dask scheduler


@dataclass
class Outcome:
    """What job `index` gave: its value, or the error it raised."""

    index: int
    value: Any = None
    error: BaseException | None = None

    @property
    def ok(self) -> bool:
        return self.error is None


class WorkerDied(Exception):
    """The worker process running a job ended without an answer (killed, out of memory)."""


class NoCluster(Exception):
    """The Dask scheduler cannot be used: dask.distributed missing, or not reachable."""


def default_workers() -> int:
    """The cores this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


def how(workers: int, dask: str | None) -> str:
    """What runs the jobs, for a person: '2 worker processes', 'the Dask cluster at ...'."""
    if dask:
        return f"the Dask cluster at {dask}"
    return "this process" if workers <= 1 else f"{workers} worker processes"


def run(
    task: Callable[..., Any],
    args: Args,
    n: int,
    workers: int = 1,
    dask: str | None = None,
    initializer: Callable[[], Any] | None = None,
    progress: Callable[[int, float], None] | None = None,
    order: list[int] | None = None,
) -> Iterator[Outcome]:
    """Outcomes of `task(*args(i))` for i in range(n), in the order they finish.

    `args(i)` runs here, when job i is handed out; an error it raises is job i's outcome.
    `initializer` runs once in each worker process; `progress(i, fraction)` is passed to
    the task as `progress=` when it runs in this process (for a bar that moves within a
    long job). `order` is the order jobs are handed out in (default 0, 1, ...): the
    longest first keeps every worker busy to the end."""
    order = list(range(n)) if order is None else list(order)
    if sorted(order) != list(range(n)):
        raise ValueError("order must hold every job index once")
    if dask:
        yield from _on_dask(task, args, order, dask)
    elif workers <= 1 or n <= 1:
        yield from _here(task, args, order, progress)
    else:
        yield from _in_processes(task, args, order, min(workers, n), initializer)


def _here(task, args: Args, order: list[int], progress) -> Iterator[Outcome]:
    for i in order:
        try:
            a = args(i)
            kw = {"progress": (lambda f, i=i: progress(i, f))} if progress is not None else {}
            yield Outcome(i, task(*a, **kw))
        except Exception as e:
            yield Outcome(i, error=e)


def _context(task):
    # forkserver (else spawn): a worker never inherits a forked copy of this process's
    # threads (tqdm's monitor, a GUI) in whatever state they were in. The server imports
    # the task's module once, and every worker forks from it with numpy and the rest loaded.
    if "forkserver" not in multiprocessing.get_all_start_methods():
        return multiprocessing.get_context("spawn")
    ctx = multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload(["__main__", task.__module__])
    return ctx


def _in_processes(task, args: Args, order: list[int], workers: int, initializer) -> Iterator[Outcome]:
    window = 2 * workers  # jobs handed out at once: every worker busy, little held in memory
    queue = order[::-1]  # popped from the end
    suspects: list[int] = []  # jobs that were running when a worker died

    def pool():
        return ProcessPoolExecutor(max_workers=workers, mp_context=_context(task), initializer=initializer)

    ex = pool()
    broken = False
    running: dict[Future, int] = {}
    try:
        while queue or running or suspects:
            if broken and not running:
                _close_broken(ex)
                ex, broken = pool(), False
            if suspects and not running:
                # one at a time: the job that kills a worker on its own is the one that fails
                outcome = _alone(ex, task, args, suspects.pop())
                broken = isinstance(outcome.error, WorkerDied)
                yield outcome
                continue
            while queue and len(running) < window:
                i = queue.pop()
                try:
                    running[_submit(ex, task, args(i))] = i
                except BrokenProcessPool:
                    suspects.append(i)
                    broken = True
                    break
                except Exception as e:
                    yield Outcome(i, error=e)
            if running:
                done, _ = wait(running, return_when=FIRST_COMPLETED)
                for fut in done:
                    i = running.pop(fut)
                    err = fut.exception()
                    if isinstance(err, BrokenProcessPool):
                        suspects.append(i)
                        broken = True
                    else:
                        yield Outcome(i, None if err else fut.result(), err)
            if broken:  # every job still running went down with the pool
                suspects.extend(running.values())
                running.clear()
    finally:
        if broken:
            _close_broken(ex)
        else:
            ex.shutdown(wait=False, cancel_futures=True)


def _submit(ex: ProcessPoolExecutor, task, a: tuple) -> Future:
    """`ex.submit`, with SIGPIPE blocked in this thread meanwhile. The pool's manager thread
    and its queue's feeder thread start in the first submit and take this thread's signal
    mask; they write to the workers' pipes, and a worker that dies breaks one. Python
    ignores SIGPIPE, so the write fails with EPIPE and the pool reports the death; but a
    process in which a library has set SIGPIPE's handler again (the ImGui Test Engine
    installs a crash handler for it) was killed there. Blocked in those threads, the signal
    is never delivered, whatever its handler."""
    if not hasattr(signal, "pthread_sigmask"):
        return ex.submit(task, *a)
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGPIPE})
    try:
        return ex.submit(task, *a)
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def _close_broken(ex: ProcessPoolExecutor) -> None:
    """Shut a pool one of whose workers died, its other workers killed first: a worker
    that dies can leave the job queue's lock taken, the others then wait on it for ever,
    and the pool's manager thread (and this process's exit, which joins it) with them.
    Seen here: a test run that had passed every test never exited."""
    for p in list((getattr(ex, "_processes", None) or {}).values()):
        if p.is_alive():
            p.kill()
    ex.shutdown(wait=False, cancel_futures=True)


def _alone(ex: ProcessPoolExecutor, task, args: Args, i: int) -> Outcome:
    try:
        fut = _submit(ex, task, args(i))
        return Outcome(i, fut.result())
    except BrokenProcessPool:
        return Outcome(i, error=WorkerDied("the worker process running it ended without an answer (out of memory?)"))
    except Exception as e:
        return Outcome(i, error=e)


def _on_dask(task, args: Args, order: list[int], address: str) -> Iterator[Outcome]:
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise NoCluster("--dask needs dask.distributed: pip install 'seam[dask]'") from None
    try:
        client = Client(address, timeout=CONNECT_TIMEOUT, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as e:
        raise NoCluster(f"cannot reach the Dask scheduler at {address}: {e}") from None
    try:
        window = 2 * max(1, sum(client.nthreads().values()))
        queue = order[::-1]
        index: dict[object, int] = {}
        pending = as_completed(loop=client.loop)
        token = os.urandom(4).hex()

        def submit(i: int):
            # a file's bytes go to a worker on their own, not inside the task's description
            a = [client.scatter(x, hash=False) if isinstance(x, bytes) and len(x) > 1 << 16 else x for x in args(i)]
            fut = client.submit(task, *a, key=f"seam-{token}-{i}", pure=False)
            index[fut.key] = i
            pending.add(fut)

        def hand_out() -> Iterator[Outcome]:
            while queue and pending.count() < window:
                i = queue.pop()
                try:
                    submit(i)
                except Exception as e:
                    yield Outcome(i, error=e)

        yield from hand_out()
        while pending.count():
            try:
                fut = next(pending)
            except OSError as e:  # the scheduler went away
                raise NoCluster(f"lost the Dask scheduler at {address}: {e}") from None
            i = index.pop(fut.key)
            if fut.status == "finished":
                yield Outcome(i, fut.result())
            else:
                yield Outcome(i, error=fut.exception() or RuntimeError(f"the task ended {fut.status}"))
            fut.release()
            yield from hand_out()
    finally:
        client.close()
