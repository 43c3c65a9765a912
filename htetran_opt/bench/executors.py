"""Where the benchmark's tasks run: in this process, a local process pool, or Ray.

Every executor offers the same three calls: ``submit(fn, *args) -> handle``,
``wait(handles) -> (done, pending)`` (blocks until at least one is done) and
``result(handle)`` (the value, or the task's exception raised here). The task functions are
plain module-level functions of :mod:`htetran_opt.bench.runner` that catch their own errors,
so an exception here means the task could not run at all (a worker died, Ray lost a node).
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
import os
from typing import Any

from htetran_opt.bench.suites import SuiteError

EXECUTORS = ("local", "ray")


class InlineExecutor:
    """Runs each task at once in this process (``--jobs 1``)."""

    name = "local"

    def __init__(self) -> None:
        self.jobs = 1

    def submit(self, fn, *args) -> cf.Future:
        fut: cf.Future = cf.Future()
        try:
            fut.set_result(fn(*args))
        except BaseException as exc:  # noqa: BLE001 - handed to the caller via result()
            if isinstance(exc, KeyboardInterrupt):
                raise
            fut.set_exception(exc)
        return fut

    def wait(self, handles):
        return set(handles), set()

    def result(self, handle) -> Any:
        return handle.result()

    def close(self) -> None:
        pass


class PoolExecutor(InlineExecutor):
    """A local process pool of ``jobs`` workers (spawned: no forked solver threads)."""

    def __init__(self, jobs: int) -> None:
        self.jobs = jobs
        self.pool = cf.ProcessPoolExecutor(max_workers=jobs,
                                           mp_context=multiprocessing.get_context("spawn"),
                                           initializer=_ignore_interrupts)

    def submit(self, fn, *args) -> cf.Future:
        return self.pool.submit(fn, *args)

    def wait(self, handles):
        done, pending = cf.wait(handles, return_when=cf.FIRST_COMPLETED)
        return done, pending

    def close(self) -> None:
        from solvers import stop

        if stop.requested() is None:
            self.pool.shutdown(wait=True, cancel_futures=True)
            return
        # interrupted: the parent stops its workers at once instead of waiting for their runs
        procs = list((getattr(self.pool, "_processes", None) or {}).values())
        self.pool.shutdown(wait=False, cancel_futures=True)
        for p in procs:
            if p.is_alive():
                p.terminate()
        for p in procs:
            p.join(timeout=2.0)


def _ignore_interrupts() -> None:
    """Pool workers leave Ctrl-C to the parent (no traceback from each worker): the parent
    terminates them when it is interrupted."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


class RayExecutor:
    """The same tasks as Ray remote functions; ``address`` None starts a local Ray."""

    name = "ray"

    def __init__(self, jobs: int | None, address: str | None = None) -> None:
        try:
            import ray
        except ImportError:
            raise SuiteError("--executor ray needs Ray: pip install 'htetran-opt[ray]'") from None
        self.ray = ray
        self.started = False
        if not ray.is_initialized():
            kw: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False,
                                  "configure_logging": False}
            if address:
                kw["address"] = address
            elif jobs:
                kw["num_cpus"] = jobs
            # workers must import this project the way the driver does
            root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
            kw["runtime_env"] = {"env_vars": {"PYTHONPATH": os.pathsep.join(
                p for p in (root, os.environ.get("PYTHONPATH", "")) if p)}}
            try:
                ray.init(**kw)
            except Exception as exc:  # noqa: BLE001 - any start failure is a user-level error
                raise SuiteError(f"--executor ray: Ray could not start "
                                 f"({type(exc).__name__}: {str(exc).splitlines()[0]})") from None
            self.started = True
        self.jobs = int(ray.available_resources().get("CPU", 1))
        self._remote: dict[Any, Any] = {}

    def submit(self, fn, *args):
        remote = self._remote.get(fn)
        if remote is None:
            remote = self._remote[fn] = self.ray.remote(num_cpus=1, max_retries=0)(fn)
        return remote.remote(*args)

    def wait(self, handles):
        handles = list(handles)
        done, pending = self.ray.wait(handles, num_returns=1)
        return set(done), set(pending)

    def result(self, handle) -> Any:
        return self.ray.get(handle)

    def close(self) -> None:
        if self.started:
            self.ray.shutdown()


def make_executor(kind: str, jobs: int, address: str | None = None):
    if kind == "local":
        return InlineExecutor() if jobs <= 1 else PoolExecutor(jobs)
    if kind == "ray":
        return RayExecutor(jobs, address)
    raise SuiteError(f"--executor: expected one of {', '.join(EXECUTORS)}, got {kind!r}")
