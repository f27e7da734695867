"""Where a study's chunks run: in this process, or on Dask distributed.

An executor is a context manager with `workers` (how many tasks run at once) and
`run(task, items, *args, describe=str)`, which yields `(item, result)` as each task
completes; an exception raised by a task is raised from `run` (the remaining tasks are
cancelled when it is left). The cluster failing the work raises a `ClusterFailure` (one line,
exit 1: not the user's mistake): `WorkerDied` for a task that Dask gives up on because every
worker that ran it died (more than its `allowed-failures`), naming the item by `describe`;
`SchedulerLost` once the client's connection to the scheduler is gone (the tasks not yet here
are lost with it; `lost` is then true, and stays so).

- `InProcess`: one task after another here; the compiled loop uses every core.
- `Dask(workers=N)`: a LocalCluster of N single-threaded worker processes, each with
  NUMBA_NUM_THREADS set to its share of the cores in its environment before it starts (so
  before numba is imported there: threads are fixed when numba loads).
- `Dask(scheduler="tcp://HOST:PORT")`: a running scheduler and its workers (start those
  with `--nthreads 1` and NUMBA_NUM_THREADS set, see docs/distributed.md). A worker that is
  lost mid-task has its tasks run again elsewhere (Dask's retries); the result is the same.
"""

from __future__ import annotations

import logging
import os
import re
import threading
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager

from syntrack.errors import UserError

CLUSTER_EXTRA = "pip install 'syntrack[cluster]'"
CONNECT_TIMEOUT_S = 30
# A LocalCluster's housekeeping, slowed: Dask's defaults (a statistical profiler sampling each
# worker every 10 ms, system and memory monitors every 0.5 s and 0.1 s, event-loop checks every
# 20 ms) took 11 % of a core on 2 idle workers here, 1.6 % with these.
QUIET_LOCAL_CLUSTER = {"distributed.worker.profile.enabled": False,
                       "distributed.admin.system-monitor.interval": "5s",
                       "distributed.worker.memory.monitor-interval": "1s",
                       "distributed.admin.tick.interval": "1s"}


class ClusterFailure(RuntimeError):
    """The cluster could not finish the work. Not a user's mistake: the CLI prints the one
    line, exit 1."""


class WorkerDied(ClusterFailure):
    """A task given up: each worker that ran it died (a run that crashes its process, a worker
    out of memory or killed)."""

    def __init__(self, what: str, deaths: int):
        times = "once" if deaths == 1 else f"{deaths} times"
        super().__init__(f"{what}: a worker died {times} running it, so Dask gave the "
                         "task up (a run that crashes its process, or workers killed or out of "
                         "memory; see the workers' logs)")


class SchedulerLost(ClusterFailure):
    """The client lost its scheduler (killed, stopped, or the network between them down): the
    tasks not yet here are lost with it. `stop_reason` is what a tune's report says."""

    stop_reason = "the scheduler was lost"

    def __init__(self, which: str):
        super().__init__(f"{which}: lost the connection to the scheduler (stopped, killed or "
                         "unreachable)")


class InProcess:
    """Runs the tasks one after another in this process, in order."""

    workers = 1
    lost = False

    def __enter__(self) -> InProcess:
        return self

    def __exit__(self, *exc) -> bool:
        return False

    def run(self, task: Callable, items: Iterable, *args, describe: Callable = str) -> Iterator:
        for item in items:
            yield item, task(*args, item)

    def __str__(self) -> str:
        return "in this process"


def require_extra(dask: bool) -> None:
    """Refuse, in one line, a sharded study (--workers, --scheduler, --resume) without the
    cluster extra: pyarrow for the shards, and Dask with `dask`."""
    names = ("pyarrow", "distributed") if dask else ("pyarrow",)
    for name in names:
        try:
            __import__(name)
        except ImportError as exc:
            raise UserError(f"--workers, --scheduler and --resume need the cluster extra "
                            f"({exc.name or name}: {exc}): {CLUSTER_EXTRA}") from None


def _distributed():
    require_extra(dask=True)
    import distributed

    # distributed logs its connections' comings and goings at INFO on stderr (a lost
    # scheduler's "Batched Comm Closed", say); a command's stderr is its own one-line report
    logging.getLogger("distributed").setLevel(max(logging.WARNING,
                                                  logging.getLogger("distributed").level))
    return distributed


def worker_threads(workers: int, cores: int | None = None) -> int:
    """NUMBA_NUM_THREADS of each of `workers` local worker processes: their share of the
    cores, at least 1."""
    cores = cores if cores is not None else (os.cpu_count() or 1)
    return max(1, cores // workers)


class Dask:
    """Runs the tasks on Dask distributed: a LocalCluster of `workers` processes, or the
    cluster of a running `scheduler` (tcp://HOST:PORT).

    Entering starts the LocalCluster in a thread and returns at once, so that the worker
    processes start while the caller goes on (loads its own compiled loop, say); the first
    `run` waits for them. Entering again, inside, does nothing (one cluster per outer `with`).
    """

    def __init__(self, workers: int | None = None, scheduler: str | None = None):
        if (workers is None) == (scheduler is None):
            raise ValueError("give workers or scheduler")
        if scheduler is not None and not re.fullmatch(r"(tcp|tls)://[^\s:/]+:\d+", scheduler):
            raise UserError(f"--scheduler {scheduler}: expected tcp://HOST:PORT")
        self.n_local, self.scheduler = workers, scheduler
        self.cluster = self.client = None
        self.workers = workers or 1
        self.lost, self.lost_error = False, None
        self._depth = 0
        self._starting: threading.Thread | None = None
        self._started: dict = {}

    def __enter__(self) -> Dask:
        self._depth += 1
        if self._depth > 1:
            return self
        distributed = _distributed()
        if self.scheduler is None:
            self._starting = threading.Thread(target=self._start_local, args=(distributed,),
                                              name="syntrack-local-cluster", daemon=True)
            self._starting.start()
            return self
        try:
            self.client = distributed.Client(self.scheduler, timeout=CONNECT_TIMEOUT_S)
            self.workers = max(1, sum(self.client.nthreads().values()))
        except OSError as exc:
            self.__exit__(None, None, None)
            raise UserError(f"--scheduler {self.scheduler}: cannot connect: {exc}") from None
        return self

    def _start_local(self, distributed) -> None:
        """In the starting thread: the cluster and its client, or the exception."""
        import dask

        try:
            with dask.config.set(QUIET_LOCAL_CLUSTER):  # the workers take it when they start
                cluster = distributed.LocalCluster(
                    n_workers=self.n_local, threads_per_worker=1, processes=True,
                    dashboard_address=None, silence_logs=40,
                    env={"NUMBA_NUM_THREADS": str(worker_threads(self.n_local))})
            self._started["cluster"] = cluster
            self._started["client"] = distributed.Client(cluster)
        except BaseException as exc:  # noqa: BLE001 - raised again by _ready, in the caller
            self._started["error"] = exc

    def _ready(self) -> None:
        """Wait for the LocalCluster being started; a one-line UserError if it cannot."""
        if self._starting is None:
            return
        self._starting.join()
        self._starting = None
        self.cluster = self._started.get("cluster")
        self.client = self._started.get("client")
        error = self._started.get("error")
        if error is not None:
            if isinstance(error, OSError):
                raise UserError(f"--workers {self.n_local}: cannot start a local cluster: "
                                f"{error}") from None
            raise error

    def __exit__(self, *exc) -> bool:
        self._depth = max(0, self._depth - 1)
        if self._depth > 0:
            return False
        if self._starting is not None:
            self._starting.join()
            self._starting = None
            self.cluster = self._started.get("cluster")
            self.client = self._started.get("client")
        if self.client is not None:
            # a client reconnecting to a lost scheduler logs an error as it is closed
            with _quiet_client_log(self.client.status != "running"):
                self.client.close()
        if self.cluster is not None:
            self.cluster.close()
        self.client = self.cluster = None
        self._started = {}
        return False

    def run(self, task: Callable, items: Iterable, *args, describe: Callable = str) -> Iterator:
        """`args` go with each task (not scattered: data scattered to workers is lost with
        them, a task's own arguments are not). Each result is released on the cluster once
        it is here, so the cluster holds only the results not yet taken."""
        from distributed import CancelledError, KilledWorker, as_completed

        self._ready()
        if self.lost or self.client.status != "running":
            raise self._lost()
        futures = {self.client.submit(task, *args, item, pure=False): item for item in items}
        try:
            for future in as_completed(futures):
                item = futures.pop(future)
                try:
                    result = future.result()
                except KilledWorker as exc:
                    raise WorkerDied(describe(item), exc.allowed_failures + 1) from None
                except (CancelledError, OSError) as exc:
                    if not self._connection_broke(future, exc):  # the task's own exception
                        raise
                    raise self._lost() from None
                future.release()
                del future
                yield item, result
        finally:
            if futures and self.client.status == "running":
                self.client.cancel(list(futures))

    def _connection_broke(self, future, exc: BaseException) -> bool:
        """Whether a result failed because the client lost the scheduler: it cancels every
        future then, or the result's transfer through the scheduler fails. Not: a task's own
        exception, or a future cancelled by someone else while connected."""
        if future.status == "error":
            return False
        if future.status == "cancelled":
            return (self.client.status != "running"
                    or getattr(exc, "reason", None) == "scheduler-connection-lost")
        return isinstance(exc, OSError)

    def _lost(self) -> SchedulerLost:
        """The error; the client is closed now, so that it stops trying to reconnect (and
        logging that it failed to, 30 s on)."""
        if self.scheduler is not None:
            error = SchedulerLost(f"--scheduler {self.scheduler}")
        else:
            error = SchedulerLost(f"--workers {self.n_local}: the local cluster's scheduler "
                                  f"{self.client.scheduler.address}")
        self.lost, self.lost_error = True, error
        with _quiet_client_log(True):
            self.client.close()
        return error

    def __str__(self) -> str:
        if self.scheduler is not None:
            return f"on {self.scheduler} ({self.workers} worker threads)"
        return f"on {self.n_local} local worker processes"


@contextmanager
def _quiet_client_log(quiet: bool):
    """distributed's client logger off while a client that lost its scheduler closes (`quiet`):
    cutting its reconnection short logs a traceback (asyncio.CancelledError) as an error."""
    log = logging.getLogger("distributed.client")
    disabled = log.disabled
    log.disabled = disabled or quiet
    try:
        yield
    finally:
        log.disabled = disabled


def executor(workers: int | None, scheduler: str | None):
    """The executor that --workers / --scheduler ask for (neither: InProcess)."""
    if workers is not None and scheduler is not None:
        raise UserError("--workers and --scheduler: give one of them (--workers starts a local "
                        "cluster, --scheduler uses a running one)")
    if workers is None and scheduler is None:
        return InProcess()
    return Dask(workers=workers, scheduler=scheduler)
