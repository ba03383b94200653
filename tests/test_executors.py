"""Sweeps over dask.distributed: DaskExecutor on a LocalCluster gives the serial result to
the bit, raises a work unit's error as the original exception, runs one BLAS thread per
worker, and connects to a scheduler by address, closing only the client it created."""

import operator

import numpy as np
import pytest

import machdyn
from machdyn.analysis.sweep import PoseOptions, evaluate_poses, grid, sweep
from machdyn.errors import MachdynError, PoseError

pytest.importorskip("distributed", reason="dask.distributed is not installed")

from machdyn.analysis.executors import DaskExecutor  # noqa: E402

POSES = grid({"X": np.linspace(-0.4, 0.4, 9)})
N_MODES = 6


@pytest.fixture(scope="module")
def local():
    """A LocalCluster of 2 worker processes, one thread each, shared by the tests here."""
    try:
        executor = DaskExecutor.local(2)
    except (OSError, RuntimeError, TimeoutError) as exc:
        pytest.skip(f"a dask LocalCluster cannot start here: {type(exc).__name__}: {exc}")
    with executor:
        yield executor


@pytest.fixture(scope="module")
def gantry_model():
    return machdyn.load(machdyn.example_path())


def same_bits(a, b) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()


def assert_identical(a, b):
    for name in ("frequency_hz", "load_N", "mode_index", "mac", "stiffness_N_per_m",
                 "poses", "n_rigid", "iterations"):
        assert same_bits(getattr(a, name), getattr(b, name)), name
    assert a.labels == b.labels
    assert a.joint_names == b.joint_names
    assert a.warnings == b.warnings
    assert a.refined_poses == b.refined_poses


def test_local_cluster_sweep_is_bit_identical_to_serial_and_process_pool(local, gantry_model):
    serial = sweep(gantry_model, POSES, n=N_MODES)
    pool = sweep(gantry_model, POSES, n=N_MODES, jobs=2)
    assert local.n_workers == 2
    distributed = sweep(gantry_model, POSES, n=N_MODES, jobs=local.n_workers, executor=local)
    assert serial.frequency_hz.shape == (9, N_MODES)
    assert_identical(distributed, serial)
    assert_identical(distributed, pool)


def test_local_workers_run_one_thread_and_one_blas_thread(local):
    assert set(local.client.nthreads().values()) == {1}

    def blas():
        from threadpoolctl import threadpool_info

        return [(i["internal_api"], i["num_threads"]) for i in threadpool_info()
                if i["user_api"] == "blas"]

    per_worker = local.client.run(blas)
    assert len(per_worker) == 2
    for libs in per_worker.values():
        assert libs, "numpy's BLAS is loaded in every worker"
        assert all(n == 1 for _, n in libs), libs
    assert list(local.worker_blas_threads().values()) == [1, 1]


def test_map_yields_in_input_order_over_several_iterables(local):
    out = local.map(operator.mul, range(20), range(20, 40))
    assert list(out) == [a * b for a, b in zip(range(20), range(20, 40))]
    assert list(local.map(operator.neg, [])) == []


def test_error_in_a_work_unit_arrives_as_the_original_exception(local, gantry_model):
    options = PoseOptions(N_MODES)
    results = local.map(evaluate_poses, [gantry_model] * 2, [[{"X": 0.0}], [{"X": 5.0}]],
                        [options] * 2)
    first = next(results)
    assert first[0].frequency_hz.size >= N_MODES
    with pytest.raises(PoseError, match="outside its travel"):
        next(results)
    # an unexpected error (not a MachdynError) travels through dask, with its type
    with pytest.raises(ZeroDivisionError):
        list(local.map(operator.truediv, [1, 2], [1, 0]))


def test_sweep_raises_a_workers_machdyn_error(local, gantry_model, monkeypatch):
    # bypass sweep's own pose check so that the error arises in a worker
    import machdyn.analysis.sweep as sweep_module

    monkeypatch.setattr(sweep_module, "check_pose", lambda model, pose: dict(pose))
    with pytest.raises(MachdynError, match="outside its travel"):
        sweep(gantry_model, [{"X": 0.0}, {"X": 5.0}], n=2, jobs=2, executor=local)


def test_executor_from_an_address_connects_and_closes_only_its_own_client(local):
    address = local.client.scheduler.address
    with DaskExecutor(address) as remote:
        assert remote.client is not local.client
        assert remote.n_workers == 2
        assert list(remote.map(operator.add, [1, 2, 3], [10, 20, 30])) == [11, 22, 33]
        own = remote.client
    assert own.status == "closed"
    # a client handed in is left open
    DaskExecutor(local.client).close()
    assert local.client.status == "running"
    assert list(local.map(abs, [-1])) == [1]


def test_spec_and_address_errors_are_machdyn_errors():
    for spec in ("local:0", "local:two", "local:-3"):
        with pytest.raises(MachdynError, match="number of local workers"):
            DaskExecutor.from_spec(spec)
    with pytest.raises(MachdynError, match="empty"):
        DaskExecutor("  ")
    with pytest.raises(MachdynError, match="cannot connect to the dask scheduler"):
        DaskExecutor.from_spec("tcp://127.0.0.1:1", timeout=1)


def test_cli_sweep_on_a_local_dask_cluster_equals_the_serial_one(capsys):
    pytest.importorskip("distributed")
    from machdyn.cli import main

    args = ["sweep", "--axis", "X=-0.4:0.4:5", "--n", "4", "--json"]
    assert main(args) == 0
    serial = capsys.readouterr().out
    assert main(args + ["--dask", "local:2"]) == 0
    assert capsys.readouterr().out == serial
    assert main(args + ["--dask", "local:2", "--jobs", "2"]) == 2
    assert "exclude each other" in capsys.readouterr().err


# ------------------------------------------------------------- bad addresses and servers
# (issue 19, item 6: 12 of 26 bad --dask inputs crashed, a silent server hung for good.
# Only loopback addresses are used here.)
@pytest.mark.parametrize("spec, words", [
    ("", "give local, local:N or the scheduler's address"),
    ("tcp://", "the port is missing"),
    ("tcp://:8786", "the host is missing"),
    ("tcp://127.0.0.1", "the port is missing"),
    ("tcp://127.0.0.1:99999", "the port '99999' is not a number 1-65535"),
    ("tcp://127.0.0.1:0", "the port '0' is not a number 1-65535"),
    ("tcp://127.0.0.1:-1", "the port '-1' is not a number 1-65535"),
    ("tcp://127.0.0.1:abc", "the port 'abc' is not a number 1-65535"),
    ("tcp://127.0.0.1:1:2", "an IPv6 address goes in brackets"),
    ("udp://127.0.0.1:8786", "the protocol 'udp' is not supported, only tcp"),
    ("inproc://x", "the protocol 'inproc' is not supported"),
    ("ucx://127.0.0.1:1", "the protocol 'ucx' is not supported"),
    ("tls://127.0.0.1:1", "tls:// needs certificates"),
    ("http://127.0.0.1:1", "the protocol 'http' is not supported"),
    ("tcp://127.0.0.1:1/path", "a path, a space, a control character"),
    ("tcp://host name:1", "a path, a space, a control character"),
    ("tcp://\x01:1", "a path, a space, a control character"),
    ("tcp://[::1:1", "the '[' of an IPv6 address is not closed"),
    ("tcp://[::g]:1", "'::g' in brackets is not an IPv6 address"),
    ("tcp://256.256.256.256:1", "'256.256.256.256' is not an IPv4 address"),
    ("tcp://-bad-.example:1", "is not a host name"),
    ("::::", "an IPv6 address goes in brackets"),
    ("local:", "must be a whole number"),
    ("local:1e3", "must be a whole number"),
    ("local:2:3", "must be a whole number"),
    ("local:0", "must be >= 1"),
])
def test_bad_dask_addresses_are_refused_before_anything_connects(monkeypatch, spec, words):
    """Each of these crashed (a TimeoutError traceback after 20-25 s) or was retried for
    the connect timeout; now each is refused by its text, naming --dask."""
    import machdyn.analysis.executors as ex

    def no_network(*args, **kw):
        raise AssertionError("a bad address must not reach the network")

    monkeypatch.setattr(ex, "_reach", no_network, raising=False)
    with pytest.raises(MachdynError) as err:
        DaskExecutor.from_spec(spec, timeout=1)
    assert str(err.value).startswith("--dask"), err.value
    assert words in str(err.value), err.value


def test_good_addresses_parse():
    from machdyn.analysis.executors import parse_address

    assert parse_address(" tcp://127.0.0.1:8786 ").uri == "tcp://127.0.0.1:8786"
    assert parse_address("localhost:8786").uri == "tcp://localhost:8786"
    assert parse_address("TCP://[::1]:1234").uri == "tcp://[::1]:1234"
    assert parse_address("tcp://sched-01.cluster.example:8786").host == \
        "sched-01.cluster.example"


def test_more_local_workers_than_cores_are_refused_before_any_starts(monkeypatch):
    """local:99999 started 99,999 worker processes (a hang); now N is at most the cores."""
    import machdyn.analysis.executors as ex

    monkeypatch.setattr(ex, "available_cores", lambda: 2, raising=False)
    monkeypatch.setattr(DaskExecutor, "local", classmethod(
        lambda cls, n: pytest.fail(f"a local cluster of {n} was started")))
    with pytest.raises(MachdynError, match=r"--dask 'local:99999': 99,999 local workers are "
                                           r"more than the 2 cores .* give local:2 or fewer"):
        DaskExecutor.from_spec("local:99999")


def _in_thread(fn, limit=60.0):
    """``fn()`` in a thread; its exception, or a failure if it has not returned within
    ``limit`` s (the code before the fix waited for a silent server for good)."""
    import threading

    box = {}

    def run():
        try:
            box["value"] = fn()
        except BaseException as exc:  # noqa: BLE001 - examined by the test
            box["error"] = exc

    t = threading.Thread(target=run, daemon=True)
    t.start()
    t.join(limit)
    assert not t.is_alive(), f"still waiting after {limit:.0f} s: it hangs"
    return box


def test_a_server_that_accepts_and_never_answers_is_given_up():
    """A loopback TCP server that accepts the connection and never sends a byte: dask's
    handshake waited for it without a limit; now the connect timeout bounds the wait."""
    import socket
    import threading

    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(8)
    held = []

    def accept():
        while True:
            try:
                held.append(server.accept()[0])
            except OSError:
                return

    threading.Thread(target=accept, daemon=True).start()
    port = server.getsockname()[1]
    try:
        box = _in_thread(lambda: DaskExecutor(f"tcp://127.0.0.1:{port}", timeout=1.0))
    finally:
        server.close()
        for c in held:
            c.close()
    assert isinstance(box.get("error"), MachdynError), box
    assert (f"the dask scheduler at tcp://127.0.0.1:{port} accepted the connection but did "
            "not answer as a dask scheduler within") in str(box["error"])
    assert held, "the server was reached"


def test_nothing_listening_is_refused_at_once():
    import socket

    probe = socket.socket()
    probe.bind(("127.0.0.1", 0))
    port = probe.getsockname()[1]
    probe.close()  # a port nothing listens on
    box = _in_thread(lambda: DaskExecutor(f"tcp://127.0.0.1:{port}", timeout=5.0))
    assert isinstance(box.get("error"), MachdynError), box
    assert "nothing listens there (connection refused)" in str(box["error"])


def test_a_scheduler_without_workers_is_refused():
    """A sweep on a scheduler without workers waited for good; now the connection needs
    one worker within the timeout."""
    distributed = pytest.importorskip("distributed")
    try:
        cluster = distributed.LocalCluster(n_workers=0, processes=False, protocol="tcp://",
                                           host="127.0.0.1", dashboard_address=None)
    except (OSError, RuntimeError, TimeoutError) as exc:
        pytest.skip(f"a dask scheduler cannot start here: {exc}")
    with cluster:
        box = _in_thread(lambda: DaskExecutor(cluster.scheduler_address, timeout=1.0))
    assert isinstance(box.get("error"), MachdynError), box
    assert "has no workers" in str(box["error"])


def test_cli_refuses_an_empty_dask_option(capsys):
    """--dask '' ran the serial sweep with exit 0."""
    from machdyn.cli import main

    assert main(["sweep", "--axis", "X=0", "--n", "2", "--dask", ""]) == 2
    err = capsys.readouterr().err
    assert err.startswith("machdyn: error: --dask ''") and "Traceback" not in err
