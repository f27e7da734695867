"""Tests that need the `cluster` extra (dask, distributed, pyarrow): skipped, each with a
reason, when one of them is not installed. Modules here import them only inside tests and
fixtures, so that they are collected (and reported as skipped) without them."""

import importlib
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
NEEDED = ("dask", "distributed", "pyarrow")
REASON = "needs the cluster extra: pip install 'syntrack[cluster]'"
START_TIMEOUT_S = 60


def _missing() -> list[str]:
    missing = []
    for name in NEEDED:
        try:
            importlib.import_module(name)
        except ImportError:
            missing.append(name)
    return missing


def pytest_collection_modifyitems(config, items):
    """Skip the items of this folder, and only those, when part of the extra is missing."""
    missing = _missing()
    if not missing:
        return
    skip = pytest.mark.skip(reason=f"{REASON} ({', '.join(missing)} missing)")
    for item in items:
        if item.path.resolve().is_relative_to(HERE):
            item.add_marker(skip)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def port_open(port: int) -> bool:
    with socket.socket() as s:
        s.settimeout(0.2)
        return s.connect_ex(("127.0.0.1", port)) == 0


class LoopbackCluster:
    """`dask scheduler` and `dask worker` processes on 127.0.0.1 (no nannies: killing a
    worker's process kills the worker)."""

    def __init__(self, n_workers: int):
        self.port = free_port()
        self.address = f"tcp://127.0.0.1:{self.port}"
        self.dask = str(Path(sys.executable).parent / "dask")
        self.env = {**os.environ, "NUMBA_NUM_THREADS": "1"}
        self.env.pop("PYTHONWARNINGS", None)
        quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
        self.scheduler = subprocess.Popen(
            [self.dask, "scheduler", "--host", "127.0.0.1", "--port", str(self.port),
             "--no-dashboard"], env=self.env, **quiet)
        self._wait(lambda: port_open(self.port), "the scheduler to listen")
        self.workers = [self.start_worker() for _ in range(n_workers)]
        self._wait(lambda: self.n_workers() == n_workers, f"{n_workers} workers")

    def start_worker(self) -> subprocess.Popen:
        return subprocess.Popen(
            [self.dask, "worker", self.address, "--host", "127.0.0.1", "--nthreads", "1",
             "--no-nanny", "--no-dashboard"], env=self.env,
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)

    def n_workers(self) -> int:
        from distributed import Client

        with Client(self.address, timeout=10) as client:
            return len(client.scheduler_info()["workers"])

    def tasks_run(self, client=None) -> int:
        """How many tasks the workers have run so far, all together (asked through `client`,
        a Client of the scheduler, or a new one)."""
        from distributed import Client

        if client is None:
            with Client(self.address, timeout=10) as client:
                return self.tasks_run(client)
        return sum(client.run(lambda dask_worker: dask_worker.state.executed_count).values())

    def kill_a_busy_worker_during(self, command: list[str], env: dict) -> tuple[int, str, bool]:
        """Start `command`, SIGKILL the first worker seen processing one of its tasks, replace
        it (stopped at the end), wait for the command: (exit code, stderr, whether it was
        still running when the worker died)."""
        from distributed import Client

        with Client(self.address, timeout=10) as client:
            pids = client.run(os.getpid)  # worker address -> its process id
            proc = subprocess.Popen(command, env=env, stdout=subprocess.DEVNULL,
                                    stderr=subprocess.PIPE, text=True)
            deadline = time.monotonic() + 90
            while not (busy := [a for a, keys in client.processing().items() if keys]):
                assert proc.poll() is None and time.monotonic() < deadline
                time.sleep(0.01)
            k, victim = next((k, p) for k, p in enumerate(self.workers)
                             if p.pid == pids[busy[0]])
            victim.send_signal(signal.SIGKILL)
            victim.wait()
            running_at_kill = proc.poll() is None
        _, err = proc.communicate(timeout=120)
        self.workers[k] = self.start_worker()
        return proc.returncode, err, running_at_kill

    def kill_the_scheduler_when(self, ready, command: list[str], env: dict
                                ) -> tuple[int, str, bool]:
        """Start `command`, SIGKILL the scheduler as soon as `ready(client)` is true (`client`:
        a Client of the scheduler, closed before the kill), wait for the command: (exit code,
        stderr, whether it was still running when the scheduler died)."""
        from distributed import Client

        proc = subprocess.Popen(command, env=env, stdout=subprocess.DEVNULL,
                                stderr=subprocess.PIPE, text=True)
        with Client(self.address, timeout=10) as client:
            deadline = time.monotonic() + 90
            while not ready(client):
                assert proc.poll() is None and time.monotonic() < deadline, proc.poll()
                time.sleep(0.01)
        self.scheduler.send_signal(signal.SIGKILL)
        self.scheduler.wait()
        running_at_kill = proc.poll() is None
        _, err = proc.communicate(timeout=120)
        return proc.returncode, err, running_at_kill

    def _wait(self, ready, what: str) -> None:
        deadline = time.monotonic() + START_TIMEOUT_S
        while not ready():
            if time.monotonic() > deadline:
                self.stop()
                raise AssertionError(f"timed out waiting for {what}")
            time.sleep(0.2)

    def processes(self) -> list[subprocess.Popen]:
        return [*self.workers, self.scheduler]

    def stop(self) -> None:
        """Workers first (a worker whose scheduler is gone keeps trying to reach it)."""
        for group in (self.workers, [self.scheduler]):
            for p in group:
                if p.poll() is None:
                    p.send_signal(signal.SIGTERM)
            for p in group:
                try:
                    p.wait(timeout=20)
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.wait()


@pytest.fixture
def nothing_listening() -> str:
    """tcp://127.0.0.1:PORT of a port that nothing listens on."""
    return f"tcp://127.0.0.1:{free_port()}"


@pytest.fixture
def loopback_clusters():
    """start(): a new LoopbackCluster of two workers, for a test that kills its scheduler; at
    the end every process of each is stopped and each scheduler's port is closed."""
    started = []

    def start() -> LoopbackCluster:
        started.append(LoopbackCluster(2))
        return started[-1]

    try:
        yield start
    finally:
        for cluster in started:
            cluster.stop()
    for cluster in started:
        assert all(p.poll() is not None for p in cluster.processes())
        assert not port_open(cluster.port)


@pytest.fixture(scope="module")
def loopback_cluster():
    """A scheduler and two single-threaded workers on 127.0.0.1, shared by a module's tests;
    at the end every process is stopped and the scheduler's port is closed."""
    cluster = LoopbackCluster(2)
    try:
        yield cluster
    finally:
        cluster.stop()
    assert all(p.poll() is not None for p in cluster.processes())
    assert not port_open(cluster.port)
