"""The certified reduced basis: its bound against exact eigenvalues (dense LAPACK on the
full pencil), its detection of missing modes (Sylvester's inertia), and sweeps with it
against the exact sweep on the same poses."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest
import scipy.linalg as la

import machdyn
from machdyn.analysis.basis import _negative_count, ritz_modes
from machdyn.analysis.sweep import grid, sweep
from machdyn.errors import MachdynError

LOW = np.linspace(1.0, 12.0, 12)


def _pencil(n=90, seed=3, low=LOW):
    """A random positive definite pencil with the low eigenvalues ``low``."""
    rng = np.random.default_rng(seed)
    q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    lam = np.sort(np.concatenate([low, rng.uniform(20, 400, n - low.size)]))
    b = rng.standard_normal((n, n))
    m = b @ b.T / n + 0.5 * np.eye(n)
    ell = la.cholesky(m, lower=True)
    # K = L Q diag(lam) Q' L': the eigenvalues of (K, M) are lam
    k = ell @ (q * lam) @ q.T @ ell.T
    return 0.5 * (k + k.T), m, lam


def test_inertia_counts_the_eigenvalues_below_a_shift():
    k, m, lam = _pencil()
    for sigma in (0.5, 3.3, 11.99, 12.01, 150.0, 500.0):
        assert _negative_count(k - sigma * m) == np.count_nonzero(lam < sigma)


@pytest.mark.parametrize("noise", [1e-4, 1e-5, 1e-6])
def test_bound_holds_and_is_within_two_orders_of_the_error(noise):
    k, m, lam = _pencil()
    _, x = la.eigh(k, m)
    rng = np.random.default_rng(7)
    basis = x[:, :16] + noise * rng.standard_normal((k.shape[0], 16))
    r = ritz_modes(k, m, basis, 10, tol=1.0)
    assert r.certified, r.reason
    f_exact, f_ritz = np.sqrt(lam[:10]), np.sqrt(r.lam)
    err = (f_ritz - f_exact) / f_exact
    assert np.all(err >= -1e-13)            # a Ritz frequency is never below the exact one
    assert np.all(err <= r.bound)           # and within its bound above it
    assert np.all(r.bound <= 100 * np.maximum(err, 1e-12))
    # the vectors are the M-orthonormal Ritz vectors
    np.testing.assert_allclose(r.vectors.T @ m @ r.vectors, np.eye(10), atol=1e-10)


def test_close_modes_keep_a_bound_from_the_whole_residual():
    # modes 4 and 5 closer together than the basis' residual: no interval of its own
    low = np.array([1.0, 2.0, 3.0, 4.0, 4.0 + 1e-9, 6.0, 7.0, 8.0, 9.0, 10.0, 11.0, 12.0])
    k, m, lam = _pencil(low=low)
    _, x = la.eigh(k, m)
    rng = np.random.default_rng(11)
    basis = x[:, :16] + 1e-6 * rng.standard_normal((k.shape[0], 16))
    r = ritz_modes(k, m, basis, 10, tol=1.0)
    assert r.certified, r.reason
    err = (np.sqrt(r.lam) - np.sqrt(lam[:10])) / np.sqrt(lam[:10])
    assert np.all(err >= -1e-13) and np.all(err <= r.bound)
    # the pair's bound is the linear one (Kahan), well above the isolated modes' (Temple)
    assert r.bound[3] > 100 * r.bound[0]


def test_mode_missing_from_the_basis_is_detected():
    k, m, lam = _pencil()
    _, x = la.eigh(k, m)
    basis = np.delete(x[:, :14], 3, axis=1)  # mode 4 is not in the subspace
    r = ritz_modes(k, m, basis, 10, tol=1.0)
    # the Ritz values alone look like an accurate spectrum (each is an exact eigenvalue)...
    assert np.allclose(r.lam, np.delete(lam, 3)[:10], rtol=1e-10)
    # ...but the inertia count finds one more eigenvalue below the last one reported
    assert not r.certified and "missing" in r.reason


def test_free_motion_is_not_certified():
    k, m, _ = _pencil()
    w, v = np.linalg.eigh(k)
    k0 = k - w[0] * np.outer(v[:, 0], v[:, 0])  # singular: a zero-energy motion
    r = ritz_modes(k0, m, np.eye(k.shape[0])[:, :20], 5)
    assert not r.certified and "positive definite" in r.reason


@pytest.fixture(scope="module")
def gantry_sweeps():
    model = machdyn.load(machdyn.example_path())
    poses = grid({"X": np.linspace(-0.4, 0.4, 41)})
    return model, poses, sweep(model, poses, n=8), sweep(model, poses, n=8, basis="reduced")


def test_reduced_sweep_within_its_bounds_of_the_exact_sweep(gantry_sweeps):
    _, _, exact, reduced = gantry_sweeps
    assert reduced.basis is not None and reduced.bound.shape == exact.frequency_hz.shape
    certified = ~reduced.exact
    assert certified.sum() >= 20  # most poses come from the basis, not the fall-back
    err = (reduced.frequency_hz - exact.frequency_hz) / exact.frequency_hz
    assert np.all(err[certified] >= -1e-12)
    assert np.all(err[certified] <= reduced.bound[certified])
    assert reduced.bound.max() <= 1e-6
    # poses solved exactly are the exact sweep's, with bound 0
    np.testing.assert_allclose(reduced.frequency_hz[~certified],
                               exact.frequency_hz[~certified], rtol=1e-12)
    assert np.all(reduced.bound[~certified] == 0)
    # the tracking and the operating point are the exact sweep's
    np.testing.assert_array_equal(reduced.mode_index, exact.mode_index)
    np.testing.assert_allclose(reduced.load_N, exact.load_N, rtol=1e-12)


def test_reduced_sweep_does_not_depend_on_the_chunks(gantry_sweeps):
    model, poses, _, reduced = gantry_sweeps
    with ThreadPoolExecutor(2) as ex:
        par = sweep(model, poses, n=8, basis="reduced", executor=ex, jobs=2)
    np.testing.assert_array_equal(par.frequency_hz, reduced.frequency_hz)
    np.testing.assert_array_equal(par.bound, reduced.bound)
    # the tracking too: a reference pose in another chunk is evaluated with the sweep's
    # basis, as it is where it is requested (before: MAC values 2.6e-9 apart)
    np.testing.assert_array_equal(par.mode_index, reduced.mode_index)
    np.testing.assert_array_equal(par.mac, reduced.mac)
    np.testing.assert_array_equal(par.min_mac, reduced.min_mac)


def test_auto_solves_exactly_where_the_basis_cannot_pay(gantry_sweeps):
    model, poses, exact, _ = gantry_sweeps
    auto = sweep(model, poses[:5], n=8, basis="auto")
    assert auto.basis is None and "more than half" in auto.basis_note
    assert "at least 72 directions" in auto.basis_note and "132 DOF" in auto.basis_note
    np.testing.assert_array_equal(auto.frequency_hz, exact.frequency_hz[:5])


def test_bad_basis_options():
    model = machdyn.load(machdyn.example_path())
    with pytest.raises(MachdynError, match="basis must be one of"):
        sweep(model, [{"X": 0.0}], basis="fast")
    with pytest.raises(MachdynError, match="tolerance"):
        sweep(model, [{"X": 0.0}], basis="reduced", basis_tol=0.0)


def test_sweep_command_writes_the_bounds(tmp_path, capsys):
    import json

    from machdyn.cli import main

    out = tmp_path / "o"
    assert main(["sweep", "--axis", "X=-0.4:0.4:5", "--basis", "reduced", "--out", str(out),
                 "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["basis"].startswith("certified reduced basis")
    bounds = [m["bound"] for p in info["poses"] for m in p["modes"]]
    assert len(bounds) == 5 * 8 and max(bounds) <= 1e-6
    rows = (out / "frequency_bounds.csv").read_text().splitlines()
    assert rows[0].startswith("X_m,solved,curve1_bound") and len(rows) == 6
    assert main(["sweep", "--basis-tol", "0"]) == 2
    assert "--basis-tol" in capsys.readouterr().err
