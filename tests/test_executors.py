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
