"""Run independent per-sequence tasks on a process pool or a dask cluster; same results either way.

A task is one call ``fn(task)`` of a picklable module-level function on a small picklable argument (paths,
parameters, a seed); it reads its own input file and returns only its own rows. The caller gets
``(index, result)`` pairs as the tasks finish, in any order, and keys its outputs by the index, so its
files are byte-identical whatever the executor or the number of workers.

Configuration (``compute.*``, checked by :func:`compute_params`; none of it changes a result, so no stage's
DVC params list it):

- ``executor``: ``processes`` (a ``ProcessPoolExecutor`` of ``n_jobs`` spawned processes; ``n_jobs`` 1 runs
  in this process) | ``dask`` (``dask.distributed``, the ``dask`` extra).
- ``address``: ``null`` starts a ``LocalCluster`` of ``n_jobs`` single-threaded worker processes; else the
  address of a running scheduler (``tcp://host:8786``), whose workers must see the same files under the
  same paths (shared storage) and have this package installed. Task arguments carry absolute paths.
- ``n_jobs``: worker processes of the pool or of the local cluster (a remote cluster has its own).

Use::

    from fqhma.compute import compute_params, executor

    with executor(compute_params(cfg)) as ex:               # one pool or cluster for the whole stage
        for i, result in ex.imap_unordered(fn, tasks):      # tasks: a list; i indexes it
            ...                                             # wrap in a progress bar of len(tasks)

    # a few tasks whose results are wanted in order, e.g. a query's tracker runs (the query's masks may
    # travel in the task: one sequence); n_tasks caps the local pool, one task runs in this process
    with executor(compute_params(cfg), n_tasks=runs) as ex:
        tracks = ex.map(track_run, [(masks, params, seed, run) for run in range(runs)])

:meth:`Executor.map` returns the results in the tasks' order. A task that raises re-raises here (a pool
worker that dies: ``concurrent.futures.process.BrokenProcessPool``); a dask worker that dies has its tasks
rerun elsewhere by the scheduler; an unreachable scheduler raises :class:`ComputeError` naming the address.
Leaving the ``with`` block by an exception (a signal the caller turns into one, as the stages' ``main``
does with SIGINT and SIGTERM) stops every worker before it propagates; spawned pool workers also die with
this process if it is killed outright (Linux ``PR_SET_PDEATHSIG``), and dask's worker processes watch
their parent themselves.
"""
from __future__ import annotations

import contextlib
import os
import signal
import sys
from dataclasses import dataclass
from typing import Any, Callable, ClassVar, Iterator, Sequence

from fqhma.config import TEXT, ConfigError, check_fields, from_config, integer, invalid, one_of, param

EXECUTORS = ("processes", "dask")


class ComputeError(ConfigError):
    """``compute.*`` cannot be served (scheduler unreachable, dask not installed); the message says why."""


@dataclass(frozen=True)
class Compute:
    """Where tasks run (the ``compute.*`` group): ``executor``, scheduler ``address`` (None: a local cluster),
    ``n_jobs`` worker processes."""

    GROUP: ClassVar[str] = "compute"

    executor: str = param("processes", one_of(EXECUTORS))
    address: str | None = param(None, TEXT.or_null(" (a local cluster of n_jobs workers)")
                                .with_words("null (a local cluster of n_jobs workers) or a scheduler address "
                                            "such as tcp://host:8786"))
    n_jobs: int = param(2, integer(1))

    def __post_init__(self):
        check_fields(self)
        if self.address is not None and self.executor != "dask":
            raise invalid("compute.address", self.address, "null unless compute.executor is dask")


def compute_params(cfg) -> Compute:
    """Validated ``compute.*`` of a composed configuration."""
    return from_config(Compute, cfg, "compute")


class Executor:
    """Base: :meth:`imap_unordered` yields ``(index, fn(tasks[index]))`` as tasks finish."""

    def imap_unordered(self, fn: Callable, tasks: Sequence) -> Iterator[tuple[int, Any]]:
        raise NotImplementedError

    def map(self, fn: Callable, tasks: Sequence) -> list:
        """The results in the tasks' order."""
        out = [None] * len(tasks)
        for i, r in self.imap_unordered(fn, tasks):
            out[i] = r
        return out

    def close(self) -> None:
        """Stop the workers (idempotent)."""


class Serial(Executor):
    """In this process, one task after another (``processes`` with ``n_jobs`` 1)."""

    def imap_unordered(self, fn, tasks):
        for i, t in enumerate(tasks):
            yield i, fn(t)


def _die_with_parent(parent: int) -> None:
    """Pool worker initializer: die when the parent dies (even by SIGKILL), leave SIGINT to the parent."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # a terminal's ^C reaches the whole group: the parent stops us
    if sys.platform.startswith("linux"):
        import ctypes

        PR_SET_PDEATHSIG = 1
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
    if os.getppid() != parent:  # the parent died before prctl
        os._exit(1)


class Processes(Executor):
    """A ``ProcessPoolExecutor`` of ``n_jobs`` spawned processes (spawn: no state inherited from the parent)."""

    def __init__(self, n_jobs: int):
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor

        self.pool = ProcessPoolExecutor(max_workers=n_jobs, mp_context=mp.get_context("spawn"),
                                        initializer=_die_with_parent, initargs=(os.getpid(),))

    def imap_unordered(self, fn, tasks):
        from concurrent.futures import as_completed

        futures = {self.pool.submit(fn, t): i for i, t in enumerate(tasks)}
        try:
            for f in as_completed(futures):
                yield futures.pop(f), f.result()
        finally:
            for f in futures:
                f.cancel()

    def close(self, kill: bool = False) -> None:
        if kill:  # an error or a signal: do not wait for the running tasks
            procs = list((getattr(self.pool, "_processes", None) or {}).values())
            for p in procs:
                with contextlib.suppress(Exception):
                    p.kill()
            self.pool.shutdown(wait=True, cancel_futures=True)
            for p in procs:
                p.join(5)
        else:
            self.pool.shutdown(wait=True)


class Dask(Executor):
    """A ``dask.distributed`` client: of a ``LocalCluster`` of ``n_jobs`` workers, or of the scheduler at
    ``address`` (connection timeout: dask's ``distributed.comm.timeouts.connect``)."""

    def __init__(self, address: str | None, n_jobs: int):
        try:
            import logging

            from distributed import Client, LocalCluster
        except ImportError:
            raise ComputeError("compute.executor = 'dask' needs dask.distributed: pip install -e '.[dask]'") from None
        self.cluster = None
        # dask's own lines (workers starting, retiring, restarted; a local nanny's traceback when a terminal's
        # ^C reaches its worker too) would bury the stage's: a task's error comes back as its exception
        logging.getLogger("distributed").setLevel(logging.CRITICAL)
        if address is None:
            # one thread per worker: a task is a Python loop over frames; processes keep numba and numpy apart.
            # The scheduler's HTTP server on a free port: with the dashboard off it still takes 8787, and a
            # second cluster on the machine (another stage, another user) warns on stderr that it is taken
            self.cluster = LocalCluster(n_workers=n_jobs, threads_per_worker=1, processes=True,
                                        dashboard_address=":0", silence_logs=logging.ERROR)
            address = self.cluster.scheduler_address
        try:
            self.client = Client(address, set_as_default=False)
        except (OSError, TimeoutError) as e:
            self._close_cluster()
            raise ComputeError(f"compute.address = {address!r}: no dask scheduler reachable there "
                               f"({type(e).__name__}: {str(e).splitlines()[0] if str(e) else 'no answer'})") from None

    def imap_unordered(self, fn, tasks):
        from distributed import as_completed

        name = getattr(fn, "__qualname__", "task")
        # pure=False: every call runs (a task's identity is its index, not a hash of its arguments)
        futures = [self.client.submit(fn, t, key=f"{name}-{i}-{os.urandom(4).hex()}", pure=False)
                   for i, t in enumerate(tasks)]
        index = {f.key: i for i, f in enumerate(futures)}
        try:
            for f in as_completed(futures, loop=self.client.loop):
                r = f.result()
                i = index[f.key]
                futures[i] = None  # release: the cluster forgets a result once it is here
                f.release()
                yield i, r
        finally:
            pending = [f for f in futures if f is not None]
            if pending:
                with contextlib.suppress(Exception):
                    self.client.cancel(pending)

    def _close_cluster(self) -> None:
        if self.cluster is not None:
            with contextlib.suppress(Exception):
                self.cluster.close(timeout=10)
            self.cluster = None

    def close(self, kill: bool = False) -> None:
        client, self.client = getattr(self, "client", None), None
        if client is not None:
            with contextlib.suppress(Exception):
                client.close(timeout=10)
        self._close_cluster()


@contextlib.contextmanager
def executor(compute: Compute, n_tasks: int | None = None) -> Iterator[Executor]:
    """The executor of ``compute``, closed on leaving (its workers killed if by an exception). ``n_tasks``
    (if known) caps the local pool: one task runs in this process under ``processes``."""
    n = compute.n_jobs if n_tasks is None else max(1, min(compute.n_jobs, n_tasks))
    if compute.executor == "dask":
        ex: Executor = Dask(compute.address, n)
    elif n == 1:
        ex = Serial()
    else:
        ex = Processes(n)
    try:
        yield ex
    except BaseException:
        ex.close(kill=True) if isinstance(ex, (Processes, Dask)) else ex.close()
        raise
    else:
        ex.close()
