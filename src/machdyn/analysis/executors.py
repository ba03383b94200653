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

import functools
import ipaddress
import logging
import math
import os
import re
import socket
import threading
import time
from contextlib import contextmanager
from dataclasses import dataclass

from ..errors import MachdynError

#: Environment of the worker processes of :meth:`DaskExecutor.local`: one BLAS thread.
WORKER_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
#: Seconds to wait for a scheduler given by address, all steps together: resolving its
#: name, the TCP connection, dask's handshake (a server that accepts and never answers is
#: given up after this time) and at least one worker.
CONNECT_TIMEOUT = 10.0
#: Dask's default scheduler port, for the examples in messages.
DEFAULT_PORT = 8786

_INSTALL = "dask.distributed is not installed (pip install 'dask[distributed]')"


def _distributed():
    try:
        import distributed
    except ImportError as exc:
        raise MachdynError(_INSTALL) from exc
    return distributed


def available_cores() -> int:
    """Cores this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # not on every platform
        return max(1, os.cpu_count() or 1)


# ------------------------------------------------------------------ scheduler addresses
_LABEL = re.compile(r"^(?!-)[A-Za-z0-9-]{1,63}(?<!-)$")
_EXAMPLE = f"tcp://host:{DEFAULT_PORT} (or host:{DEFAULT_PORT}, tcp://[::1]:{DEFAULT_PORT})"


@dataclass(frozen=True)
class SchedulerAddress:
    """A dask scheduler's TCP address: ``host`` (a name, an IPv4 or an IPv6 address) and
    ``port``."""

    host: str
    port: int

    @property
    def uri(self) -> str:
        """``tcp://host:port``, an IPv6 address in brackets."""
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"tcp://{host}:{self.port}"


def parse_address(text: str) -> SchedulerAddress:
    """``tcp://HOST:PORT`` or ``HOST:PORT`` -> :class:`SchedulerAddress`, checked before
    anything connects: the scheme (tcp only: ``tls://`` needs certificates, which a
    ``distributed.Client`` made in Python carries), a host name of letters, digits, dots and
    hyphens or an IP address (IPv6 in brackets), a port 1-65535, nothing after it. Raises
    :class:`MachdynError` that says what is wrong and what is expected."""
    if not isinstance(text, str):
        raise MachdynError(f"the address of the dask scheduler must be text, got {text!r}")
    raw = text.strip()
    if not raw:
        raise MachdynError(f"the address of the dask scheduler is empty; give {_EXAMPLE}")

    def bad(why: str) -> MachdynError:
        return MachdynError(f"{raw!r} is not a dask scheduler address: {why}; give {_EXAMPLE}")

    rest = raw
    if "://" in raw:
        scheme, rest = raw.split("://", 1)
        if scheme.lower() == "tls":
            raise bad("tls:// needs certificates, which cannot be given here; connect a "
                      "distributed.Client with its security in Python and pass that client "
                      "to DaskExecutor")
        if scheme.lower() != "tcp":
            raise bad(f"the protocol {scheme!r} is not supported, only tcp")
    if any(c in rest for c in "/?#@") or any(c.isspace() or not c.isprintable() for c in rest):
        raise bad("it has characters that belong to no host and port (a path, a space, a "
                  "control character)")
    if rest.startswith("["):
        close = rest.find("]")
        if close < 0:
            raise bad("the '[' of an IPv6 address is not closed")
        host, after = rest[1:close], rest[close + 1:]
        try:
            ipaddress.IPv6Address(host)
        except ValueError:
            raise bad(f"{host!r} in brackets is not an IPv6 address") from None
        if not after.startswith(":"):
            raise bad("the port is missing after the IPv6 address")
        port_text = after[1:]
    else:
        host, sep, port_text = rest.rpartition(":")
        if not sep:
            raise bad("the port is missing")
        if ":" in host:
            raise bad("an IPv6 address goes in brackets")
        if not host:
            raise bad("the host is missing")
        if re.fullmatch(r"[0-9.]+", host):
            try:
                ipaddress.IPv4Address(host)
            except ValueError:
                raise bad(f"{host!r} is not an IPv4 address") from None
        elif len(host) > 253 or not all(_LABEL.match(x) for x in host.rstrip(".").split(".")):
            raise bad(f"{host!r} is not a host name (letters, digits and hyphens between dots)")
    if not port_text:
        raise bad("the port is missing")
    if not port_text.isascii() or not port_text.isdigit() or not 1 <= int(port_text) <= 65535:
        raise bad(f"the port {port_text!r} is not a number 1-65535")
    return SchedulerAddress(host, int(port_text))


def _within(seconds: float, fn, what: str):
    """``fn()`` in a daemon thread, waited for at most ``seconds``: name resolution and
    dask's handshake can block beyond any timeout of their own. ``what`` says what is
    waited for, in the message of the :class:`MachdynError` raised when time runs out."""
    box: dict = {}

    def run():
        try:
            box["value"] = fn()
        except BaseException as exc:  # noqa: BLE001 - handed to the caller
            box["error"] = exc

    worker = threading.Thread(target=run, name="machdyn-dask-connect", daemon=True)
    worker.start()
    worker.join(max(0.0, seconds))
    if worker.is_alive():
        raise MachdynError(f"{what} within {seconds:.3g} s")
    if "error" in box:
        raise box["error"]
    return box["value"]


def _reach(address: SchedulerAddress, timeout: float) -> str:
    """Check that a dask scheduler answers at ``address`` within ``timeout`` (s): the name
    resolves, a TCP connection opens, and the server answers dask's handshake. Returns the
    URI of the IP address reached. Each failure is a :class:`MachdynError` that says which
    step failed."""
    start = time.monotonic()

    def left() -> float:
        return timeout - (time.monotonic() - start)

    where = f"the dask scheduler at {address.uri}"
    try:
        infos = _within(left(), lambda: socket.getaddrinfo(
            address.host, address.port, type=socket.SOCK_STREAM),
            f"cannot connect to {where}: its name {address.host!r} did not resolve")
    except socket.gaierror as exc:
        raise MachdynError(f"cannot connect to {where}: the host name {address.host!r} does "
                           f"not resolve ({exc.strerror or exc})") from None
    refused = None
    for family, kind, proto, _name, sockaddr in infos:
        if left() <= 0:
            break
        try:
            with socket.socket(family, kind, proto) as sock:
                sock.settimeout(left())
                sock.connect(sockaddr)
        except ConnectionRefusedError as exc:
            refused = exc
            continue
        except TimeoutError:
            break
        except OSError as exc:
            raise MachdynError(f"cannot connect to {where}: {exc.strerror or exc}") from None
        reached = SchedulerAddress(sockaddr[0], address.port).uri
        _within(left() + 1.0, functools.partial(_handshake, reached, max(0.1, left())),
                f"{where} accepted the connection but did not answer as a dask scheduler")
        return reached
    if refused is not None:
        raise MachdynError(f"cannot connect to {where}: nothing listens there (connection "
                           f"refused); start the scheduler (dask scheduler --port "
                           f"{address.port}) or check the address") from None
    raise MachdynError(f"cannot connect to {where}: no answer within {timeout:.3g} s (the "
                       "host is unreachable, or a firewall drops the connection)")


def _handshake(uri: str, timeout: float) -> None:
    """Open and close a dask comm to ``uri`` (dask's handshake), in an event loop of this
    thread, cancelled after ``timeout``: ``distributed.comm.connect`` itself waits for the
    other side's handshake without a time limit."""
    import asyncio

    from distributed.comm import connect

    async def probe():
        comm = await asyncio.wait_for(connect(uri, timeout=timeout), timeout)
        await comm.close()

    try:
        asyncio.run(probe())
    except (asyncio.TimeoutError, TimeoutError):
        raise MachdynError(f"the dask scheduler at {uri} accepted the connection but did "
                           f"not answer as a dask scheduler within {timeout:.3g} s") from None
    except OSError as exc:
        raise MachdynError(f"the dask scheduler at {uri} closed the connection during dask's "
                           f"handshake ({exc}): is it a dask scheduler, of a version that "
                           "speaks with this one?") from None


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
        self._client = None
        self._owns_client = False
        if isinstance(client_or_address, str):
            if not (isinstance(timeout, (int, float)) and math.isfinite(timeout)
                    and timeout > 0):
                raise MachdynError(f"the timeout to connect to a dask scheduler must be a "
                                   f"number of seconds > 0, got {timeout!r}")
            address = parse_address(client_or_address)
            self._client = _connect(address, timeout)
            self._owns_client = True
        else:
            self._client = client_or_address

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
        processes, :meth:`local`; N at most the cores this process may use), ``local`` (one
        process per available core) or a scheduler address (``tcp://host:8786``, see
        :func:`parse_address`). Errors name ``--dask``."""
        text = spec.strip() if isinstance(spec, str) else ""
        if not text:
            raise MachdynError(f"--dask {spec!r}: give local, local:N or the scheduler's "
                               f"address, e.g. {_EXAMPLE}")
        cores = available_cores()
        if text.lower() == "local":
            return cls.local(cores)
        if text.lower().startswith("local:"):
            count = text.split(":", 1)[1].strip()
            if not (count.isascii() and count.isdigit()):
                raise MachdynError(f"--dask {spec!r}: the number of local workers must be "
                                   f"a whole number 1-{cores}, got {count!r}")
            n = int(count)
            if n < 1:
                raise MachdynError(f"--dask {spec!r}: the number of local workers must be "
                                   f">= 1, got {n}")
            if n > cores:
                raise MachdynError(f"--dask {spec!r}: {n:,} local workers are more than the "
                                   f"{cores} cores this process may use (each worker is a "
                                   f"process); give local:{cores} or fewer, or local")
            return cls.local(n)
        try:
            return cls(text, timeout=timeout)
        except MachdynError as exc:
            raise MachdynError(f"--dask: {exc}") from None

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


def _connect(address: SchedulerAddress, timeout: float):
    """A ``distributed.Client`` of the scheduler at ``address`` with at least one worker,
    all within ``timeout`` seconds (:data:`CONNECT_TIMEOUT`)."""
    distributed = _distributed()
    start = time.monotonic()

    def left() -> float:
        return max(0.1, timeout - (time.monotonic() - start))

    reached = _reach(address, timeout)
    where = f"the dask scheduler at {address.uri}"
    try:
        client = _within(left() + 1.0, lambda: distributed.Client(
            reached, timeout=left(), set_as_default=False),
            f"cannot connect to {where}: it did not complete the connection")
    except MachdynError:
        raise
    except Exception as exc:  # noqa: BLE001 - dask raises many kinds; the address is at fault
        raise MachdynError(f"cannot connect to {where}: {type(exc).__name__}: {exc}") from None
    try:
        client.wait_for_workers(1, timeout=left())
    except Exception:  # noqa: BLE001 - dask's WorkerStartTimeoutError and others
        client.close()
        raise MachdynError(f"{where} has no workers (waited {timeout:.3g} s in all): start "
                           f"some with 'dask worker {address.uri}'") from None
    return client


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
