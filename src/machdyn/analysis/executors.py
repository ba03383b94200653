"""Executors that :func:`~machdyn.analysis.sweep.sweep` can map its work units over.

:func:`~machdyn.analysis.sweep.sweep` takes any object with ``.map(fn, iterable)`` that
yields the results in input order, as a ``concurrent.futures`` executor does.
:class:`DaskExecutor` is that object for a ``dask.distributed`` cluster: a laptop's
``LocalCluster`` or a scheduler that runs on other machines. The work units are pure
(:func:`~machdyn.analysis.sweep.summarise_poses`), so the result is the same to the bit
whatever the executor and the number of workers.

Worker setup. Dask workers run tasks in threads, and
:func:`~machdyn.analysis.sweep.blas_threads` only limits BLAS on a process's main thread
(OpenBLAS ignores thread-count changes made from other threads while its pool threads
live). Small dense systems are fastest on one BLAS thread with parallelism across poses, so
start workers with one thread each and one BLAS thread, the variables set *before* the
worker process starts (numpy reads them when it loads)::

    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1 \\
        dask worker tcp://scheduler:8786 --nworkers 8 --nthreads 1

or, in Python, ``LocalCluster(n_workers=2, threads_per_worker=1)`` (processes), which
:meth:`DaskExecutor.local` creates with those variables set for its workers. Every worker
needs machdyn (and the model's files are read where the sweep is called: workers receive
the loaded model, not paths).

``dask`` and ``distributed`` are imported inside the functions here, so that the core of
machdyn does not need them.
"""

from __future__ import annotations

import logging
import os
from contextlib import contextmanager

from ..errors import MachdynError

#: Environment of the worker processes of :meth:`DaskExecutor.local`: one BLAS thread.
WORKER_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
#: Seconds to wait for a scheduler given by address.
CONNECT_TIMEOUT = 10.0

_INSTALL = "dask.distributed is not installed (pip install 'dask[distributed]')"


def _distributed():
    try:
        import distributed
    except ImportError as exc:
        raise MachdynError(_INSTALL) from exc
    return distributed


class DaskExecutor:
    """``.map(fn, iterable)`` over a ``dask.distributed`` client, results in input order.

    ``client_or_address`` is a ``distributed.Client`` (used as is and left open) or the
    address of a running scheduler, e.g. ``"tcp://host:8786"`` (a client is created, and
    closed by :meth:`close` or at the end of a ``with`` block). An exception raised in a
    work unit reaches the caller of ``map`` as the original exception (type, message and
    attributes), when its result is reached in input order.
    """

    def __init__(self, client_or_address, *, timeout: float = CONNECT_TIMEOUT):
        self._cluster = None
        if isinstance(client_or_address, str):
            distributed = _distributed()
            address = client_or_address.strip()
            if not address:
                raise MachdynError("the address of the dask scheduler is empty")
            try:
                self._client = distributed.Client(address, timeout=timeout,
                                                  set_as_default=False)
            except (OSError, TimeoutError, ValueError) as exc:
                raise MachdynError(f"cannot connect to the dask scheduler at {address!r}: "
                                   f"{exc}") from None
            self._owns_client = True
        else:
            self._client = client_or_address
            self._owns_client = False

    @classmethod
    def local(cls, n_workers: int = 2, **cluster_kwargs) -> DaskExecutor:
        """A new ``LocalCluster`` of ``n_workers`` processes with one thread each and one
        BLAS thread (:data:`WORKER_ENV`), without dashboard and with logging at warning
        level; :meth:`close` shuts it down. ``cluster_kwargs`` go to ``LocalCluster``."""
        if n_workers < 1:
            raise MachdynError(f"a local dask cluster needs at least 1 worker, got {n_workers}")
        distributed = _distributed()
        import dask

        options = dict(n_workers=n_workers, threads_per_worker=1, processes=True,
                       dashboard_address=None, silence_logs=logging.WARNING,
                       env=dict(WORKER_ENV))
        options.update(cluster_kwargs)
        # The nanny puts ``pre-spawn-environ`` into the environment before it starts the
        # worker process, so the variables hold when numpy loads there (``env`` is set in
        # the worker once started: too late for BLAS). The caller's environment takes
        # precedence over that configuration, and a BLAS of several threads changes
        # results in the last bits, so the caller's values are replaced while the nannies
        # are created (each keeps its environment for restarts) and restored afterwards.
        spawn_env = dict(dask.config.get("distributed.nanny.pre-spawn-environ", {}) or {})
        spawn_env.update(WORKER_ENV)
        with _environ(WORKER_ENV), \
                dask.config.set({"distributed.nanny.pre-spawn-environ": spawn_env}):
            cluster = distributed.LocalCluster(**options)
        try:
            client = distributed.Client(cluster, set_as_default=False)
        except BaseException:
            cluster.close()
            raise
        out = cls(client)
        out._owns_client = True
        out._cluster = cluster
        return out

    @classmethod
    def from_spec(cls, spec: str, *, timeout: float = CONNECT_TIMEOUT) -> DaskExecutor:
        """The executor a command-line option names: ``local:N`` (a new local cluster of N
        processes, :meth:`local`), ``local`` (one process per available core) or a
        scheduler address (``tcp://host:8786``)."""
        text = spec.strip()
        if text.lower() == "local":
            try:
                cores = len(os.sched_getaffinity(0))
            except AttributeError:  # not on every platform
                cores = os.cpu_count() or 1
            return cls.local(cores)
        if text.lower().startswith("local:"):
            count = text.split(":", 1)[1].strip()
            try:
                n = int(count)
            except ValueError:
                raise MachdynError(f"--dask {spec!r}: the number of local workers must be "
                                   f"an integer, got {count!r}") from None
            if n < 1:
                raise MachdynError(f"--dask {spec!r}: the number of local workers must be "
                                   f">= 1, got {n}")
            return cls.local(n)
        return cls(text, timeout=timeout)

    @property
    def client(self):
        """The ``distributed.Client`` the work goes through."""
        return self._client

    @property
    def n_workers(self) -> int:
        """Tasks the cluster runs at once (worker threads over all workers, at least 1):
        the ``jobs`` to give :func:`~machdyn.analysis.sweep.sweep` so that the poses are cut
        into enough chunks for every worker."""
        return max(1, sum(self._client.nthreads().values()))

    def worker_blas_threads(self) -> dict[str, int]:
        """The BLAS thread count of every worker (the largest over its BLAS libraries; 0
        where none is loaded). Above 1, results may differ from a serial run in the last
        bits and small systems run slower: a caller can warn and point to the worker setup
        of this module's documentation."""
        return self._client.run(_blas_threads)

    def map(self, fn, *iterables, timeout: float | None = None, chunksize: int = 1):
        """Submit ``fn(*args)`` for every ``args`` of ``zip(*iterables)`` at once, as
        ``concurrent.futures.Executor.map`` does, and return an iterator over the results
        in input order. An exception raised by a call is raised, as the original exception,
        when its result is reached. Each call is its own task (``pure=False``: never deduplicated or
        cached). ``timeout`` (s, from this call) bounds the wait for each result;
        ``chunksize`` is accepted for compatibility and ignored (a sweep's work units are
        chunks already). Closing the iterator early or an exception cancels the tasks not
        yet read."""
        del chunksize
        items = [tuple(args) for args in zip(*iterables)]
        if not items:
            return iter(())
        client = self._client
        # one argument (the tuple) per task, each task with a unique key
        futures = client.map(_Call(fn), items, pure=False, key=_keys(fn, len(items)))
        return self._results(futures, timeout)

    def _results(self, futures, timeout):
        import time

        deadline = None if timeout is None else time.monotonic() + timeout
        try:
            for f in futures:
                left = None if deadline is None else max(0.0, deadline - time.monotonic())
                out = f.result(timeout=left)
                if isinstance(out, _Raised):
                    raise out.exc
                yield out
        finally:
            pending = [f for f in futures if not f.done()]
            if pending:
                self._client.cancel(pending)

    def close(self) -> None:
        """Close the client and the local cluster if this executor created them."""
        if self._owns_client and self._client is not None:
            self._client.close()
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None
        self._owns_client = False

    def __enter__(self) -> DaskExecutor:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        where = "local cluster" if self._cluster is not None else "scheduler"
        address = getattr(getattr(self._client, "scheduler", None), "address", "?")
        return f"DaskExecutor({where} {address})"


def _blas_threads() -> int:
    """In a worker: the largest thread count of the BLAS libraries loaded."""
    import numpy  # noqa: F401  (loads numpy's BLAS)
    from threadpoolctl import threadpool_info

    return max((i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"),
               default=0)


@contextmanager
def _environ(values: dict[str, str]):
    """``os.environ`` with ``values`` set, restored afterwards."""
    old = {k: os.environ.get(k) for k in values}
    os.environ.update(values)
    try:
        yield
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


class _Call:
    """``fn(*args)`` as a function of one argument tuple (picklable if ``fn`` is).

    A :class:`~machdyn.errors.MachdynError` (bad input, not a fault of the worker) comes
    back as a value, :class:`_Raised`, so that workers do not log it as a failed task; the
    caller raises it. Other exceptions fail the task and travel through dask."""

    def __init__(self, fn):
        self.fn = fn
        self.__name__ = getattr(fn, "__name__", "call")

    def __call__(self, args: tuple):
        try:
            return self.fn(*args)
        except MachdynError as exc:
            return _Raised(exc)


class _Raised:
    """An expected exception raised by a work unit, to be raised again by the caller."""

    def __init__(self, exc: BaseException):
        self.exc = exc


def _keys(fn, n: int) -> list[str]:
    """Unique task keys named after ``fn`` (what the dashboard and logs show)."""
    import uuid

    name = getattr(fn, "__name__", "call").strip("_") or "call"
    token = uuid.uuid4().hex
    return [f"machdyn-{name}-{token}-{i}" for i in range(n)]
