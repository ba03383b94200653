"""The same answer whatever the round-off: decisions that a BLAS kernel, a DOF order or the
sign of a round-off entry must not change (issue 19).

Each test builds two inputs that are the same problem in exact arithmetic but round off
differently (a permuted DOF order, a mesh read twice with coordinates 1e-16 apart, a
turned copy) and asks for the same result."""

import importlib

import numpy as np
import pytest
import scipy.linalg as la
import scipy.sparse as sp
from helpers import beam, slender_section

import machdyn
from machdyn.fe.craig_bampton import craig_bampton


# ---------------------------------------------------------------- Craig–Bampton clusters
def _segmented_beam(n=20, every=5):
    """A beam whose interface nodes cut its interior into equal segments: the
    fixed-interface modes come in clusters of n / every equal frequencies."""
    b = beam("col", 1.0, n, slender_section(0.05, 0.03))
    st = machdyn.prepare(machdyn.Model(bodies=(b,)), dense=True)
    k, m = np.asarray(st.K), np.asarray(st.M)
    nodes = np.arange(0, n + 1, every)
    bdofs = np.concatenate([np.arange(6 * i, 6 * i + 6) for i in nodes])
    return k, m, bdofs


def _reduce(k, m, bdofs, interior, n_modes, inertia):
    order = np.concatenate([bdofs, interior])
    kk, mm = sp.csr_matrix(k[np.ix_(order, order)]), sp.csr_matrix(m[np.ix_(order, order)])
    return craig_bampton(kk, mm, bdofs.size, n_modes=n_modes, inertia=inertia)


def _clamped_frequencies(cb, n=12):
    """The reduced body clamped at its first interface point (6 DOF), in the inverse form
    (M x = mu K x), whose lowest modes are accurate to round-off however high the highest
    Ritz value of the corrections is."""
    kr, mr = cb.K[6:, 6:], cb.M[6:, 6:]
    mu = la.eigh(mr, kr, eigvals_only=True)[::-1][:n]
    return np.sqrt(1.0 / mu) / (2 * np.pi)


@pytest.mark.parametrize("inertia", [False, True])
def test_a_cluster_of_repeated_fixed_interface_modes_is_kept_whole(inertia):
    """Four equal segments: 6 modes would cut the second cluster of four, and which two of
    its four modes a cut keeps depends on round-off (here: the interior DOF order, which
    is what a different BLAS kernel changes too). The cluster is kept whole and said so,
    so the reduced body's frequencies agree to round-off whatever the order."""
    k, m, bdofs = _segmented_beam()
    interior = np.setdiff1d(np.arange(k.shape[0]), bdofs)
    a = _reduce(k, m, bdofs, interior, 6, inertia)
    b = _reduce(k, m, bdofs, interior[::-1], 6, inertia)
    fixed = np.sqrt(la.eigh(k[np.ix_(interior, interior)], m[np.ix_(interior, interior)],
                            eigvals_only=True)[:12]) / (2 * np.pi)
    # the cluster really is there: modes 5-8 equal to round-off, distinct from mode 4
    assert np.ptp(fixed[4:8]) < 1e-9 * fixed[4] and fixed[4] - fixed[3] > 1e-3 * fixed[4]
    assert a.n_modes - a.n_corrections == 8 and "kept 8 fixed-interface modes instead of 6" \
        in a.note
    np.testing.assert_allclose(_clamped_frequencies(a), _clamped_frequencies(b), rtol=1e-10)


def test_a_cut_between_clusters_keeps_the_count():
    k, m, bdofs = _segmented_beam()
    interior = np.setdiff1d(np.arange(k.shape[0]), bdofs)
    cb = _reduce(k, m, bdofs, interior, 8, False)
    assert cb.n_modes == 8 and cb.note == ""


def test_a_cluster_is_kept_whole_by_the_sparse_eigensolver_too(monkeypatch):
    """The ARPACK path (large interiors) asks for modes beyond the count to see where a
    cluster at the cut ends."""
    cbm = importlib.import_module("machdyn.fe.craig_bampton")  # the module, not the function
    monkeypatch.setattr(cbm, "DENSE_INTERIOR", 10)
    k, m, bdofs = _segmented_beam(n=40, every=10)
    interior = np.setdiff1d(np.arange(k.shape[0]), bdofs)
    a = _reduce(k, m, bdofs, interior, 6, False)
    b = _reduce(k, m, bdofs, interior[::-1], 6, False)
    assert a.n_modes == 8 and b.n_modes == 8
    np.testing.assert_allclose(_clamped_frequencies(a), _clamped_frequencies(b), rtol=1e-9)
