"""Substructuring: bodies that no axis moves condensed once into a modal body, against the
full model on the same poses (frequencies, joint loads), and the inputs it refuses."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

import machdyn
from machdyn.analysis.sweep import grid, sweep
from machdyn.errors import ModelError
from machdyn.substructure import substructure

sys.path.insert(0, str(Path(__file__).parents[1] / "benchmarks"))
from grid_model import grid_with_head  # noqa: E402


@pytest.fixture(scope="module")
def grid_models():
    """A 6 x 6 welded grid (crossings on nodes) with a head moving along its middle
    x-beam; every other beam condensed."""
    model = grid_with_head(n_beams=6, elements=10, line=3)
    rest = [b.name for b in model.bodies if b.name[0] in "xy" and b.name != "x3"]
    return model, rest


@pytest.mark.parametrize("n_modes", [0, 10])
def test_condensed_grid_matches_the_full_model(grid_models, n_modes):
    model, rest = grid_models
    sub = substructure(model, rest, n_modes=n_modes)
    assert sub.n_dof_full > machdyn.prepare(sub.model).n_dof
    poses = grid({"X": np.linspace(-0.4, 0.4, 5)})
    full = sweep(model, poses, n=8, refine_poses=0)
    red = sweep(sub.model, poses, n=8, refine_poses=0)
    # the joint loads come from the interface: static condensation is exact there
    np.testing.assert_allclose(red.load_N, full.load_N, rtol=1e-9, atol=1e-9)
    err = np.abs(red.frequency_hz / full.frequency_hz - 1).max()
    # the interior's inertia corrections alone give 1e-4; with 10 modes below 1e-6
    assert err < (1e-4 if n_modes == 0 else 1e-6), err
    assert np.all(red.frequency_hz >= full.frequency_hz * (1 - 1e-12))  # a Ritz reduction


def test_more_modes_converge(grid_models):
    model, rest = grid_models
    pose = [{"X": 0.1}]
    full = sweep(model, pose, n=8).frequency_hz[0]
    errs = [np.abs(sweep(substructure(model, rest, n_modes=k).model, pose, n=8)
                   .frequency_hz[0] / full - 1).max() for k in (0, 4, 10)]
    assert errs[0] > errs[1] > errs[2]


def test_refusals(grid_models):
    model, rest = grid_models
    with pytest.raises(ModelError, match="moves along body 'x3'"):
        substructure(model, rest + ["x3"])                    # the head's rail
    with pytest.raises(ModelError, match="an axis moves body 'head'"):
        substructure(model, rest + ["head"])
    with pytest.raises(ModelError, match="no body 'nope'"):
        substructure(model, ["nope"])
    coarse = grid_with_head(n_beams=6, elements=7, line=3)   # crossings between nodes
    names = [b.name for b in coarse.bodies if b.name[0] in "xy" and b.name != "x3"]
    with pytest.raises(ModelError, match="between its nodes"):
        substructure(coarse, names)


def test_auto_basis_declines_where_it_does_not_certify_its_training_poses():
    """The large grid, condensed: its Ritz subspace is small (at most half the model), but
    the symmetric grid's close pairs of modes keep the bounds above the tolerance at most
    poses; solving them twice would be slower, so 'auto' solves exactly."""
    model = grid_with_head()
    rest = [b.name for b in model.bodies if b.name[0] in "xy" and b.name != "x10"]
    sub = substructure(model, rest, n_modes=20).model
    poses = grid({"X": np.linspace(-0.5, 0.5, 9)})
    auto = sweep(sub, poses, n=10, refine_poses=0, basis="auto")
    assert auto.basis is None and "did not certify its training poses" in auto.basis_note
    exact = sweep(sub, poses, n=10, refine_poses=0)
    np.testing.assert_array_equal(auto.frequency_hz, exact.frequency_hz)


def test_reduced_basis_certifies_the_condensed_small_grid(grid_models):
    model, rest = grid_models
    sub = substructure(model, rest, n_modes=10).model
    poses = grid({"X": np.linspace(-0.4, 0.4, 21)})
    red = sweep(sub, poses, n=8, refine_poses=0, basis="reduced")
    exact = sweep(sub, poses, n=8, refine_poses=0)
    assert not red.exact.any()                      # every pose from the basis
    err = (red.frequency_hz - exact.frequency_hz) / exact.frequency_hz
    assert np.all(err >= -1e-12) and np.all(err <= red.bound) and red.bound.max() <= 1e-6


def test_an_empty_set_is_refused(grid_models):
    model, _ = grid_models
    with pytest.raises(ModelError, match="no bodies given"):
        substructure(model, [])


def test_modes_command_condenses_on_request(capsys):
    import json

    from machdyn.cli import main

    path = str(machdyn.example_path("cantilever"))
    assert main(["modes", path, "--n", "6", "--json"]) == 0
    full = [m["frequency_hz"] for m in json.loads(capsys.readouterr().out)["modes"]]
    assert main(["modes", path, "--n", "6", "--json", "--substructure", "be*",
                 "--substructure-modes", "8"]) == 0
    out = capsys.readouterr()
    red = [m["frequency_hz"] for m in json.loads(out.out)["modes"]]
    assert "condensed into one modal body: 2 interface nodes" in out.err
    np.testing.assert_allclose(red, full, rtol=1e-6)
    assert main(["modes", path, "--substructure", "nope"]) == 2
    assert "names no body" in capsys.readouterr().err
    assert main(["modes", path, "--substructure", "beam", "--substructure-modes", "-1"]) == 2


def test_condensed_body_carries_the_mass_of_its_beams(grid_models):
    """The modal body's mass and centre of mass (from its reduced matrices) are those of
    the beams it replaces: rho A L each, centred on the beams' midpoints."""
    model, rest = grid_models
    sub = substructure(model, rest, n_modes=4)
    body = sub.model.body(sub.body).reduced
    beams = [model.body(n) for n in rest]
    masses = np.array([b.material.density * b.section.A * b.length for b in beams])
    mids = np.array([0.5 * (np.asarray(b.start) + np.asarray(b.end)) for b in beams])
    np.testing.assert_allclose(body.mass, masses.sum(), rtol=1e-12)
    np.testing.assert_allclose(body.centre, masses @ mids / masses.sum(), atol=1e-9)
    with pytest.raises(ModelError, match="n_modes must be >= 0"):
        substructure(model, rest, n_modes=-1)


def test_model_file_section_condenses_at_load(tmp_path):
    """``substructure:`` in the model file condenses its bodies when the file is loaded:
    the same frequencies as the full model (1e-6) and as the Python call (1e-12); the
    condensed body takes the section's name. A pattern that names no body, a body that an
    axis moves and a negative mode count are errors at the section's line."""
    from machdyn.model.loader import ModelFileError

    text = machdyn.example_path("cantilever").read_text()
    path = tmp_path / "condensed.yaml"
    path.write_text(text + "\nsubstructure: {bodies: ['be*'], modes: 8, name: frame}\n")
    line = len(text.splitlines()) + 2
    model = machdyn.load(path)
    assert [b.name for b in model.bodies] == ["frame"]
    assert model.points[0].body == "frame"
    full = machdyn.load(machdyn.example_path("cantilever"))
    f = machdyn.modes_at(model, n=6).frequency_hz
    np.testing.assert_allclose(f, machdyn.modes_at(full, n=6).frequency_hz, rtol=1e-6)
    by_call = substructure(full, ["beam"], n_modes=8, name="frame").model
    np.testing.assert_allclose(f, machdyn.modes_at(by_call, n=6).frequency_hz, rtol=1e-12)

    path.write_text(text + "\nsubstructure: {bodies: [column]}\n")
    with pytest.raises(ModelFileError, match=rf"condensed.yaml:{line}: substructure.bodies: "
                                             r"'column' names no body; the model's bodies "
                                             r"are beam"):
        machdyn.load(path)
    path.write_text(text + "\nsubstructure: {bodies: [beam], modes: -1}\n")
    with pytest.raises(ModelFileError, match=rf"condensed.yaml:{line}: substructure.modes"):
        machdyn.load(path)
    moved = text.replace("points:", "axes:\n  X: {direction: [1, 0, 0], min: -0.1, max: 0.1, "
                                    "moves: [beam]}\n\npoints:")
    path.write_text(moved + "\nsubstructure: {bodies: [beam]}\n")
    with pytest.raises(ModelFileError, match=r"substructure.bodies: an axis moves body "
                                             r"'beam'"):
        machdyn.load(path)
