"""The column example's reduced column against the unreduced solid (issue 12): the coupled
machine's lowest twelve frequencies at the top of the slide's travel, with the example's
reduction (40 fixed-interface modes and the inertia corrections) and with plain
Craig–Bampton of the same modes. The reference, the machine with every DOF of the solid
(about 37,000), comes from benchmarks/column_full.py."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parents[1] / "benchmarks"))
from column_full import column, errors, with_column  # noqa: E402


@pytest.fixture(scope="module")
def col():
    return column()


def test_the_example_column_is_within_1e6_of_the_unreduced_solid(col):
    """Where the slide is highest (Z = 0.55 m, the largest errors of the travel's two ends)
    every one of the lowest twelve frequencies lies within 1e-6 of the solid's, and above
    it (a Ritz subspace); plain Craig–Bampton with the same 40 modes misses by more than
    1e-3, so the corrections, not the modes, make the difference."""
    assert col.modes == 40
    model, red = with_column(col, col.modes, inertia=True)
    assert red.n_modes == 40 + 96                       # six corrections a point
    err, ref = errors(model, red, col, 0.55)
    assert np.all(err > -1e-9), err
    assert np.abs(err).max() < 1e-6, err
    plain_model, plain = with_column(col, col.modes, inertia=False)
    plain_err, _ = errors(plain_model, plain, col, 0.55, reference=ref)
    assert np.all(plain_err > -1e-9) and plain_err.max() > 1e-3, plain_err
    assert np.all(np.abs(err) <= plain_err + 1e-9)
    # the example as loaded is this reduction
    loaded = next(b for b in col.model.bodies if b.name == "column").reduced
    assert loaded.n_modes == red.n_modes
    assert np.allclose(loaded.K, red.K, rtol=1e-9, atol=1e-9 * np.abs(red.K).max())
