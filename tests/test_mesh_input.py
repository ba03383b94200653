"""Solid meshes as a user gives them (issue 19, items 3, 5 and 6): interfaces that say what
they took and refuse what is ambiguous, node ids as the mesh file numbers them, mesh files
that meshio cannot read, and limits checked before gmsh or the reduction start.

The clamped prism's reference is independent of the interface couplings: the unreduced
solid (machdyn.fe's K and M of the same mesh) with every DOF of the clamped face removed
(a face clamped in the FE sense), solved by ARPACK.
"""

import json
import textwrap

import numpy as np
import pytest
import scipy.sparse.linalg as sla

import machdyn
from machdyn import fe
from machdyn.cli import main
from machdyn.errors import ModelError
from machdyn.fe import mesh as fe_mesh

A, L = 0.05, 0.5          # the prism: 50 mm square, 0.5 m long along z, clamped at z = 0
STEEL = {"E": 2.1e11, "nu": 0.3, "density": 7850.0}


@pytest.fixture(scope="module")
def prism(tmp_path_factory):
    """A hex20 prism 2 x 2 x 10 written as a Gmsh file, and the gmsh API's mesh of it."""
    folder = tmp_path_factory.mktemp("prism")
    api = fe.box_mesh(size=(A, A, L), divisions=(2, 2, 10), element="hex", order=2,
                      path=folder / "prism.msh")
    return folder, api


def write_model(folder, base: str, extra_joints: str = "", name: str = "machine.yaml"):
    path = folder / name
    path.write_text(textwrap.dedent(f"""\
        machdyn: 1
        gravity: [0, 0, 0]
        materials:
          steel: {{E: {STEEL['E']}, nu: {STEEL['nu']}, density: {STEEL['density']}}}
        bodies:
          prism:
            type: modal
            mesh: {{file: prism.msh}}
            material: steel
            modes: 12
            interfaces:
              base: {{at: [{A / 2}, {A / 2}, 0], {base}}}
              tip: {{at: [{A / 2}, {A / 2}, {L}], on: z1, radius: 1.0}}
        joints:
          - {{name: clamp, type: fixed, bodies: [ground, prism], at: [{A / 2}, {A / 2}, 0]}}
        """) + extra_joints)
    return path


def clamped_reference(mesh, face: str, n: int = 2) -> np.ndarray:
    """Lowest frequencies (Hz) of the unreduced solid with every DOF of ``face`` held."""
    mat = fe.Material(STEEL["E"], STEEL["nu"], STEEL["density"])
    k, m = fe.stiffness(mesh, mat), fe.mass(mesh, mat)
    held = (3 * mesh.node_set(face)[:, None] + np.arange(3)).ravel()
    free = np.setdiff1d(np.arange(3 * mesh.n_nodes), held)
    lam = sla.eigsh(k[free][:, free].tocsc(), n + 2, m[free][:, free].tocsc(), sigma=0,
                    which="LM", v0=np.ones(len(free)))[0]
    return np.sort(np.sqrt(lam))[:n] / (2 * np.pi)


# -- interfaces that hold the body ------------------------------------------------------


def test_a_clamp_needs_its_kind_and_rigid_clamps_the_face(prism):
    """An interface that a fixed joint holds, written without kind, was taken as
    distributing: only the face's mean motion held, first mode 2.5 % low on this prism, no
    message. Now it is refused at its line; kind: rigid gives the solid with the face
    clamped (its DOF removed) to 1e-8, kind: distributing stays possible when said."""
    folder, _ = prism
    ref = clamped_reference(fe.read_mesh(folder / "prism.msh"), "z0")
    with pytest.raises(ModelError, match=r"machine.yaml:12: bodies\.prism\.interfaces\.base: "
                                         r"fixed joint 'clamp' holds this interface: .*kind: "
                                         r"rigid .*kind: distributing"):
        machdyn.load(write_model(folder, "on: z0, radius: 1.0"))
    rigid = machdyn.modes_at(machdyn.load(write_model(folder, "on: z0, radius: 1, kind: rigid")),
                             n=2)
    assert rigid.frequency_hz == pytest.approx(ref, rel=1e-8)
    soft = machdyn.modes_at(machdyn.load(write_model(folder, "on: z0, radius: 1, "
                                                             "kind: distributing")), n=2)
    assert np.all(soft.frequency_hz < ref * (1 - 1e-2))   # holds less: 2.5 % lower here


def test_a_spring_support_needs_its_kind_too(prism):
    folder, _ = prism
    spring = ("  - {name: pad, type: spring, bodies: [ground, prism], "
              f"at: [{A / 2}, {A / 2}, {L}], stiffness: [1e8, 1e8, 1e8, 1e5, 1e5, 1e5]}}\n")
    with pytest.raises(ModelError, match=r"interfaces\.tip: spring 'pad' holds this interface"):
        machdyn.load(write_model(folder, "on: z0, radius: 1, kind: rigid", spring))


def test_a_clamp_radius_that_misses_part_of_its_set_is_refused(prism):
    """A radius that takes only part of the named set clamped that part, silently. Now the
    counts are named (computed here from the mesh's coordinates) with the radius that would
    take the whole set; without a radius the whole set is taken."""
    folder, api = prism
    mesh = fe.read_mesh(folder / "prism.msh")
    face = mesh.node_set("z0")
    d = np.linalg.norm(mesh.points[face] - [A / 2, A / 2, 0], axis=1)
    r = 0.02
    inside = int(np.sum(d <= r))
    assert 0 < inside < len(face)
    with pytest.raises(ModelError, match=rf"machine.yaml:12: bodies\.prism\.interfaces\.base: "
                                         rf".*radius 0\.02 m takes {inside} of the "
                                         rf"{len(face)} nodes of node set 'z0'.* at least "
                                         rf"{d.max():.6g} m"):
        machdyn.load(write_model(folder, f"on: z0, radius: {r}, kind: rigid"))
    # a carriage pad (no joint holds it) takes part of its set, as it should
    model = machdyn.load(write_model(folder, "on: z0, kind: rigid").parent
                         / "machine.yaml")
    tip = next(b for b in model.bodies if b.name == "prism").reduced.patches[1]
    assert tip["nodes"] == tip["set_nodes"] == len(mesh.node_set("z1"))


def test_check_reports_each_patch_and_the_modal_body(prism, capsys):
    """check (and --json) says what each interface took and the body's mass, centre and
    inertia: against the box's closed forms m = rho a^2 L, centre (a/2, a/2, L/2),
    I = m (a^2 + L^2) / 12 about x and y and m a^2 / 6 about z."""
    folder, _ = prism
    path = write_model(folder, "on: z0, radius: 1, kind: rigid")
    pad = path.read_text().replace("on: z1, radius: 1.0}", "on: z1, radius: 0.02}")
    path.write_text(pad)
    assert main(["check", "--json", str(path)]) == 0
    info = json.loads(capsys.readouterr().out)
    (body,) = info["modal_bodies"]
    mass = STEEL["density"] * A * A * L
    assert body["mass_kg"] == pytest.approx(mass, rel=1e-9)
    assert body["centre_m"] == pytest.approx([A / 2, A / 2, L / 2], rel=1e-9)
    expect = mass * np.diag([(A**2 + L**2) / 12, (A**2 + L**2) / 12, A**2 / 6])
    assert np.abs(np.array(body["inertia_kg_m2"]) - expect).max() < 1e-9 * expect.max()
    mesh = fe.read_mesh(folder / "prism.msh")
    top = mesh.node_set("z1")
    near = int(np.sum(np.linalg.norm(mesh.points[top] - [A / 2, A / 2, L], axis=1) <= 0.02))
    base, tip = body["patches"]
    assert (base["name"], base["kind"], base["nodes"], base["node_set"], base["set_nodes"]) \
        == ("base", "rigid", len(mesh.node_set("z0")), "z0", len(mesh.node_set("z0")))
    assert (tip["kind"], tip["nodes"], tip["set_nodes"], tip["radius_m"]) \
        == ("distributing", near, len(top), 0.02)
    assert base["area_m2"] == pytest.approx(A * A, rel=1e-12)
    assert main(["check", str(path)]) == 0
    text = capsys.readouterr().out
    assert "modal body prism: 9.8125 kg, centre of mass (0.025, 0.025, 0.25) m" in text
    assert "(kg m^2)" in text and f"z1 ({len(top)} nodes)" in text


# -- node ids ---------------------------------------------------------------------------


def write_inp_with_ids(path, points, cells, element, ids, sets=None):
    """An Abaqus deck whose node labels are ``ids`` (any order) instead of 1..n."""
    lines = ["*HEADING", "ids not 1..n", "*NODE, NSET=NALL"]
    lines += [f"{i}, {x:.17g}, {y:.17g}, {z:.17g}" for i, (x, y, z) in zip(ids, points)]
    lines.append(f"*ELEMENT, TYPE={element}, ELSET=SOLID")
    for n, e in enumerate(cells, start=1):
        labels = [str(n)] + [str(ids[i]) for i in e]
        lines += [", ".join(labels[s:s + 8]) + ("," if s + 8 < len(labels) else "")
                  for s in range(0, len(labels), 8)]
    for name, idx in (sets or {}).items():
        lines.append(f"*NSET, NSET={name}")
        lines += [", ".join(str(ids[i]) for i in idx[s:s + 8]) for s in range(0, len(idx), 8)]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_patch_nodes_are_the_mesh_files_node_ids(tmp_path, prism):
    """Patch(nodes=) took 0-based indices, so the ids a user reads in the mesh file tied
    other nodes. Now ids are the file's (Abaqus labels, Gmsh tags), indices= takes indices,
    and an id that does not exist is refused."""
    _, api = prism
    rng = np.random.default_rng(5)
    ids = 1000 + 7 * rng.permutation(api.n_nodes)
    face = api.node_set("x1")
    inp = write_inp_with_ids(tmp_path / "prism.inp", api.points, api.cells, "C3D20", ids,
                             {"FACE": face})
    mesh = fe.read_mesh(inp)
    assert np.array_equal(mesh.node_ids, ids)
    point = (A, A / 2, L / 2)
    by_ids = fe.coupling.patch_nodes(mesh, fe.Interface("p", point, fe.Patch(nodes=ids[face])))
    assert np.array_equal(by_ids, np.sort(face)) and np.array_equal(by_ids,
                                                                    mesh.node_set("FACE"))
    by_index = fe.coupling.patch_nodes(mesh, fe.Interface("p", point, fe.Patch(indices=face)))
    assert np.array_equal(by_index, np.sort(face))
    with pytest.raises(fe.PatchError, match=r"interface 'p': no node with id 5\b"):
        fe.coupling.patch_nodes(mesh, fe.Interface("p", point, fe.Patch(nodes=[5, *ids[face]])))
    # a Gmsh file keeps gmsh's node tags, the same as the gmsh API's mesh of it
    folder, _ = prism
    msh = fe.read_mesh(folder / "prism.msh")
    assert np.array_equal(msh.node_ids, api.node_ids)
    tags = api.node_ids[api.node_set("z1")]
    got = fe.coupling.patch_nodes(msh, fe.Interface("t", (A / 2, A / 2, L),
                                                    fe.Patch(nodes=tags)))
    assert np.array_equal(got, msh.node_set("z1"))
    # from arrays there are no ids: said, not guessed
    bare = fe.make_mesh(api.points, api.cells, api.cell_type)
    with pytest.raises(fe.PatchError, match="no node ids"):
        fe.coupling.patch_nodes(bare, fe.Interface("t", point, fe.Patch(nodes=[1, 2, 3])))


def test_interface_by_node_ids_in_a_model_file(prism):
    folder, api = prism
    tags = api.node_ids[api.node_set("z0")]
    nodes = ", ".join(str(int(t)) for t in tags)
    model = machdyn.load(write_model(folder, f"nodes: [{nodes}], kind: rigid"))
    base = next(b for b in model.bodies if b.name == "prism").reduced.patches[0]
    assert base["nodes"] == len(tags) and base["node_set"] == "node ids"
    with pytest.raises(ModelError, match=r"interfaces\.base: .*no node with id 999999"):
        machdyn.load(write_model(folder, f"nodes: [999999, {nodes}], kind: rigid",
                                 name="bad.yaml"))


# -- mesh files meshio cannot read -----------------------------------------------------


def test_unreadable_mesh_files_are_model_errors_with_the_reason(tmp_path, prism):
    """meshio exits the process (SystemExit 1) when its reader fails, with the reason
    printed and lost; machdyn.load raised SystemExit. Now: a ModelError with meshio's
    reason, and in a model file the file's line and field."""
    deck = tmp_path / "deck.inp"
    deck.write_text("*NODE\n1, 0, 0, 0\n2, 1, 0, 0\n3, 0, 1, 0\n4, 0, 0, 1\n"
                    "*ELEMENT, TYPE=C3D4X, ELSET=E\n1, 1, 2, 3, 4\n*STEP\n*STATIC\n*END STEP\n")
    with pytest.raises(ModelError, match=r"deck.inp: cannot read the mesh: Element type not "
                                         r"available: C3D4X"):
        fe.read_mesh(deck)
    folder, _ = prism
    model = write_model(folder, "on: z0, kind: rigid").read_text().replace(
        "prism.msh", str(deck))
    bad = tmp_path / "m.yaml"
    bad.write_text(model)
    with pytest.raises(ModelError, match=r"m.yaml:8: bodies\.prism\.mesh: .*Element type not "
                                         r"available"):
        machdyn.load(bad)
    assert main(["check", str(bad)]) == 2


def test_an_unreadable_drawn_surface_is_a_model_error(tmp_path):
    """The same meshio exit behind a rigid body's ``surface:`` (an STL that is not one)."""
    # an ASCII STL cut inside a facet: meshio's reader fails and meshio exits
    (tmp_path / "part.stl").write_bytes(b"solid x\nfacet normal 0 0 1\nouter loop\n"
                                        b"vertex 0 0 0\nvertex 1 0 0\n")
    path = tmp_path / "m.yaml"
    path.write_text("machdyn: 1\nbodies:\n  head: {type: rigid, mass: 1.0, com: [0, 0, 0], "
                    "inertia: [1, 1, 1], surface: part.stl}\n"
                    "joints:\n  - {name: j, type: fixed, bodies: [ground, head], "
                    "at: [0, 0, 0]}\n")
    with pytest.raises(ModelError, match=r"m.yaml:3: bodies\.head\.surface: .*part.stl: "
                                         r"cannot read the surface: \S"):
        machdyn.load(path)


def test_truncated_and_inconsistent_inp_files_name_the_line(tmp_path, prism):
    _, api = prism
    ids = np.arange(1, api.n_nodes + 1)
    whole = write_inp_with_ids(tmp_path / "whole.inp", api.points, api.cells, "C3D20", ids)
    text = whole.read_text().splitlines(keepends=True)
    first = next(i for i, t in enumerate(text) if t.startswith("*ELEMENT"))
    # cut inside the 7th element (three lines of 21 numbers each)
    cut = tmp_path / "cut.inp"
    cut.write_text("".join(text[:first + 1 + 3 * 6 + 1]))
    with pytest.raises(ModelError, match=rf"cut.inp:{first + 2}: the \*ELEMENT block of line "
                                         rf"{first + 1} ends with an incomplete element \(8 "
                                         r"numbers where an element has 21"):
        fe.read_mesh(cut)
    # cut inside a node line
    node_cut = tmp_path / "node_cut.inp"
    node_cut.write_text("".join(text[:10]) + text[10][:text[10].rindex(",")] + "\n")
    with pytest.raises(ModelError, match=r"node_cut.inp:11: a node line must be its id and "
                                         r"three coordinates"):
        fe.read_mesh(node_cut)
    missing = tmp_path / "missing.inp"
    missing.write_text("".join(t.replace(f"{api.n_nodes},", "99999,", 1) if i > first else t
                               for i, t in enumerate(text)))
    with pytest.raises(ModelError, match="refers to node 99999, which no \\*NODE line defines"):
        fe.read_mesh(missing)
    twice = tmp_path / "twice.inp"
    twice.write_text("".join(text[:first]) + "*NODE\n99999, 0, 0, 0\n" + "".join(text[first:]))
    with pytest.raises(ModelError, match=rf"twice.inp:{first + 1}: a second \*NODE block"):
        fe.read_mesh(twice)


# -- limits before the work -------------------------------------------------------------


def column_model(folder, mesh: str, name="column.yaml"):
    path = folder / name
    path.write_text(textwrap.dedent(f"""\
        machdyn: 1
        gravity: [0, 0, 0]
        materials:
          steel: {{E: 2.1e11, nu: 0.3, density: 7850}}
        bodies:
          col:
            type: modal
            mesh: {{generate: column, {mesh}}}
            material: steel
            modes: 4
            interfaces:
              base: {{at: [0, 0, 0], on: base, radius: 1.0, kind: rigid}}
        joints:
          - {{name: foot, type: fixed, bodies: [ground, col], at: [0, 0, 0]}}
        """))
    return path


def test_generated_column_limits_before_gmsh_starts(tmp_path, monkeypatch):
    """element_size 0.015 on a 0.6 x 0.6 x 2 m column ran past 150 s with no limit and
    width 1e29 crashed inside gmsh; now both are refused at their field before gmsh is
    called (column_mesh is replaced by one that fails if called)."""
    def no_gmsh(*args, **kw):
        raise AssertionError("gmsh was started")

    monkeypatch.setattr(fe, "column_mesh", no_gmsh)
    big = "width: 0.6, depth: 0.6, height: 2.0, wall: 0.04"
    with pytest.raises(ModelError, match=r"column.yaml:8: bodies\.col\.mesh\.element_size: .*"
                                         r"would have at least [\d,]+ nodes, more than the "
                                         r"100,000"):
        machdyn.load(column_model(tmp_path, f"{big}, element_size: 0.015"))
    with pytest.raises(ModelError, match=r"bodies\.col\.mesh\.width: 1e\+29 m lies outside"):
        machdyn.load(column_model(tmp_path, "width: 1e29, depth: 0.6, height: 2.0, "
                                            "wall: 0.04, element_size: 0.08"))
    with pytest.raises(ModelError, match=r"bodies\.col\.mesh\.ribs\[0\]: a diaphragm at 3 m"):
        machdyn.load(column_model(tmp_path, f"{big}, element_size: 0.08, ribs: [3.0]"))


@pytest.mark.parametrize("size, order", [(0.06, 1), (0.03, 1), (0.06, 2), (0.1, 2)])
def test_the_column_estimate_is_a_lower_bound(size, order):
    """The estimate that refuses a column before meshing never exceeds gmsh's mesh (so
    nothing that fits is refused), and is not far below it (coarse meshes, with most
    nodes on the surface, lie farthest above it: 4.3 times here)."""
    args = dict(width=0.3, depth=0.2, height=0.5, wall=0.03, element_size=size, order=order,
                ribs=[0.25])
    nodes, elements = fe_mesh.column_estimate(**args)
    mesh = fe.column_mesh(**args)
    assert nodes <= mesh.n_nodes <= 6 * nodes
    assert elements <= len(mesh.cells) <= 6 * elements


def test_mesh_file_limits(tmp_path, monkeypatch):
    """A mesh beyond the node limit is refused while its *NODE block is read, before meshio
    parses it (the limit is lowered here to keep the file small)."""
    monkeypatch.setattr(fe_mesh, "MAX_MESH_NODES", 10)
    path = tmp_path / "many.inp"
    path.write_text("*NODE\n" + "".join(f"{i}, {i}, 0, 0\n" for i in range(1, 20)))
    with pytest.raises(ModelError, match="many.inp: the mesh has 11 nodes, more than the 10"):
        fe.read_mesh(path)
    monkeypatch.setattr(fe_mesh, "MAX_MESH_FILE_BYTES", 100)
    with pytest.raises(ModelError, match="bytes, more than the 100 machdyn reads"):
        fe.read_mesh(path)


def test_meshing_a_generated_column_shows_progress(tmp_path, monkeypatch):
    """Meshing and reducing a generated column ran for minutes with nothing on the screen:
    it now runs inside a progress bar whose first step is the meshing."""
    import machdyn.fe.progress as progress

    seen = []
    real = progress.steps

    def recording(total, title, show=None):
        ctx = real(total, title, show=False)

        class Rec:
            def __enter__(self):
                st = ctx.__enter__()
                step = st.step
                st.step = lambda d: (seen.append(d), step(d))[1]
                return st

            def __exit__(self, *exc):
                return ctx.__exit__(*exc)

        return Rec()

    monkeypatch.setattr(progress, "steps", recording)
    monkeypatch.setenv("MACHDYN_CACHE", str(tmp_path / "cache"))
    machdyn.load(column_model(tmp_path, "width: 0.3, depth: 0.2, height: 0.5, wall: 0.03, "
                                        "element_size: 0.1, order: 1"))
    assert seen[0] == "mesh (gmsh)" and "store" in seen and len(seen) >= 5


# -- rails on modal bodies ----------------------------------------------------------------


def test_a_guide_on_a_modal_body_needs_rail_nodes(prism):
    folder, _ = prism
    guide = ("  - {name: g, type: linear_guide, rail_body: prism, carriage_body: slide, "
             f"direction: [0, 0, 1], normal: [1, 0, 0], carriages: [{{name: c1, at: [{A}, "
             f"{A / 2}, 0.2]}}], law: {{type: constant, normal: 1e9, lateral: 1e9}}}}\n")
    path = write_model(folder, "on: z0, radius: 1, kind: rigid", guide)
    text = path.read_text().replace(
        "joints:", "  slide: {type: point_mass, mass: 1.0, at: [0.05, 0.025, 0.2]}\njoints:")
    path.write_text(text)
    with pytest.raises(ModelError, match=r"machine.yaml:17: joints\[1\]\.rail_nodes: "
                                         r"rail_body 'prism' is a modal body: name the node "
                                         r"set .* with rail_nodes \(its node sets: none\)"):
        machdyn.load(path)
