"""Import of reduced matrices made by other FE programs (machdyn.io.reduced_import).

The reference body is built here, independently of the readers: a free-free steel beam of
machdyn beam elements on a skew axis, reduced by Craig-Bampton (written out below with numpy)
to its two end nodes (6 DOF each) and four fixed-interface modes. It is written as bundles
(.npz, Matrix Market; SI and mm-t-s), as Nastran OP4 (text by pyNastran's writer, binary by
the Fortran-record writer below), as Nastran punch DMIG cards and as Abaqus matrix-input
files; each is read back and must give the frequencies of the body that wrote it, with the
first end node clamped, to 1e-9, and its nodes, ids and sets. Then every corrupt or
inconsistent file gives its ModelError, naming the file and the problem.
"""

import json
import struct

import numpy as np
import pytest
import scipy.io as sio
import scipy.linalg as sla
import scipy.sparse as sp
import yaml

import machdyn
from machdyn.errors import ModelError
from machdyn.io import reduced_import as ri
from machdyn.reduced import ReducedBody
from machdyn.sections import material, rectangle

STEEL = material(210.0e9, 7850.0, nu=0.3)
N_MODES = 4
IDS = (101, 202)


# --------------------------------------------------------------------- the reference body
def _rigid(nodes, dofs, about):
    r = np.zeros((dofs * len(nodes), 6))
    for i, x in enumerate(nodes):
        dx, dy, dz = np.asarray(x) - about
        t = np.array([[1, 0, 0, 0, dz, -dy], [0, 1, 0, -dz, 0, dx], [0, 0, 1, dy, -dx, 0],
                      [0, 0, 0, 1, 0, 0], [0, 0, 0, 0, 1, 0], [0, 0, 0, 0, 0, 1]], float)
        r[dofs * i: dofs * i + dofs] = t[:dofs]
    return r


def craig_bampton_beam(n_modes=N_MODES, elements=10):
    """(ReducedBody, full M, full K): the beam reduced to its end nodes and n_modes modes."""
    start = np.array([0.1, -0.2, 0.3])
    axis = np.array([1.0, 0.5, 0.3]) / np.linalg.norm([1.0, 0.5, 0.3])
    end = start + 1.2 * axis
    beam = machdyn.BeamBody("beam", tuple(start), tuple(end), rectangle(0.06, 0.04), STEEL,
                            orientation=(0.0, 0.0, 1.0), elements=elements)
    structure = machdyn.prepare(machdyn.Model(bodies=(beam,)), dense=True)
    k, m = np.asarray(structure.K), np.asarray(structure.M)
    nodes = structure.parts["beam"].nodes
    n = k.shape[0]
    b = np.r_[0:6, n - 6:n]
    i = np.setdiff1d(np.arange(n), b)
    psi = -np.linalg.solve(k[np.ix_(i, i)], k[np.ix_(i, b)])
    lam, phi = sla.eigh(k[np.ix_(i, i)], m[np.ix_(i, i)], subset_by_index=[0, n_modes - 1])
    t = np.zeros((n, 12 + n_modes))
    t[b, :12] = np.eye(12)
    t[np.ix_(i, np.arange(12))] = psi
    t[np.ix_(i, np.arange(12, 12 + n_modes))] = phi
    kr, mr = t.T @ k @ t, t.T @ m @ t
    kr, mr = 0.5 * (kr + kr.T), 0.5 * (mr + mr.T)
    centre = 0.5 * (start + end)
    r = _rigid(nodes, 6, centre)
    rm = r.T @ m @ r  # the full beam's rigid-body mass about its centre
    body = ReducedBody(nodes=nodes[[0, -1]].copy(), node_ids=IDS, dofs_per_node=6,
                       n_modes=n_modes, K=kr, M=mr, mass=beam.mass, centre=centre,
                       inertia=rm[3:, 3:], node_sets={"ends": (0, 1), "left": (0,)},
                       modal_damping=np.linspace(0.01, 0.04, n_modes), source="test beam")
    return body


@pytest.fixture(scope="module")
def body():
    return craig_bampton_beam()


def clamped_hz(K, M, fixed=6):
    """Frequencies (Hz) with the first ``fixed`` DOF held (the first end node)."""
    lam = sla.eigh(np.asarray(K)[fixed:, fixed:], np.asarray(M)[fixed:, fixed:],
                   eigvals_only=True)
    return np.sqrt(lam) / (2 * np.pi)


def assert_same_body(got, ref, ids=IDS, sets=True):
    f_ref = clamped_hz(ref.K, ref.M)
    f_got = clamped_hz(got.K, got.M)
    np.testing.assert_allclose(f_got, f_ref, rtol=1e-9, atol=0)
    assert got.node_ids == tuple(ids)
    np.testing.assert_allclose(got.nodes, ref.nodes, rtol=0, atol=1e-12)
    assert got.dofs_per_node == ref.dofs_per_node and got.n_modes == ref.n_modes
    assert got.mass == pytest.approx(ref.mass, rel=1e-9)
    np.testing.assert_allclose(got.centre, ref.centre, atol=1e-9)
    np.testing.assert_allclose(got.inertia, ref.inertia, rtol=1e-6,
                               atol=1e-9 * np.abs(ref.inertia).max())
    if sets:
        assert got.node_sets == ref.node_sets


def test_reference_body_is_a_good_craig_bampton_body(body):
    """The reduced beam keeps the full beam's rigid-body mass and its low clamped modes."""
    assert body.mass == pytest.approx(7850 * 0.06 * 0.04 * 1.2)
    assert body.n_dof == 16
    f = clamped_hz(body.K, body.M)
    assert np.all(np.diff(f) >= 0) and f[0] > 10.0


# ------------------------------------------------------------------------- bundles
def _manifest(body, stiffness, mass, units=None, scale=None, **extra):
    """A manifest dict for ``body``; ``scale`` = (length, mass) factors from SI to the file."""
    ls, ms = scale or (1.0, 1.0)
    data = {"format": "machdyn-reduced-1", "dofs_per_node": 6, "n_modes": body.n_modes,
            "nodes": [{"id": g, "xyz": [float(v) * ls for v in x]}
                      for g, x in zip(body.node_ids, body.nodes)],
            "stiffness": stiffness, "mass": mass,
            "mass_properties": {"mass": body.mass * ms,
                                "centre": [float(v) * ls for v in body.centre],
                                "inertia": (body.inertia * ms * ls ** 2).tolist()},
            "node_sets": {"ends": [101, 202], "left": [101]}}
    if units is not None:
        data["units"] = units
    data.update(extra)
    return data


def _write_yaml(path, data):
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def to_mm_t_s(body):
    """K, M in mm-t-s-N. A length in mm is 1000 x the length in m, and energies in N mm are
    1000 x those in N m: with D = 1000 on translations (1 on rotations and modal
    coordinates), u_mm = D u_m and 1/2 u_mm' K_mm u_mm = 1000 * 1/2 u_m' K u_m, so
    K_mm = 1000 D^-1 K D^-1; kinetic energy the same way for M (t, t mm, t mm^2)."""
    d = np.ones(body.n_dof)
    for i in range(len(body.nodes)):
        d[6 * i: 6 * i + 3] = 1000.0
    dinv = np.diag(1.0 / d)
    return 1000.0 * dinv @ body.K @ dinv, 1000.0 * dinv @ body.M @ dinv


def test_bundle_npz_si(tmp_path, body):
    np.savez(tmp_path / "mats.npz", stiff=body.K, mass=body.M)
    _write_yaml(tmp_path / "body.yaml", _manifest(body, "mats.npz:stiff", "mats.npz:mass",
                                                  modal_damping=0.02))
    got = ri.load_reduced(tmp_path / "body.yaml")
    assert_same_body(got, body)
    np.testing.assert_array_equal(got.modal_damping, np.full(N_MODES, 0.02))
    assert ri.load_reduced(tmp_path).node_ids == IDS  # the folder holding body.yaml


def test_bundle_matrix_market_mm_t_s(tmp_path, body):
    k, m = to_mm_t_s(body)
    sio.mmwrite(tmp_path / "K.mtx", sp.coo_matrix(k), symmetry="general", precision=17)
    sio.mmwrite(tmp_path / "M.mtx", 0.5 * (m + m.T), symmetry="symmetric", precision=17)
    data = _manifest(body, "K.mtx", "M.mtx", units={"length": "mm", "mass": "t", "time": "s"},
                     scale=(1e3, 1e-3), modal_damping=[0.01, 0.02, 0.03, 0.04])
    _write_yaml(tmp_path / "body.yaml", data)
    got = ri.load_reduced(tmp_path / "body.yaml")
    assert_same_body(got, body)
    # the same with the short units string and a JSON manifest
    data["units"] = "mm-t-s-N"
    (tmp_path / "body.json").write_text(json.dumps(data))
    assert_same_body(ri.load_reduced(tmp_path / "body.json"), body)


def test_bundle_mm_t_s_without_mass_properties(tmp_path, body):
    """Absent mass properties are computed from M and the node coordinates."""
    k, m = to_mm_t_s(body)
    np.save(tmp_path / "K.npy", k)
    np.save(tmp_path / "M.npy", m)
    data = _manifest(body, "K.npy", "M.npy", units="mm-t-s", scale=(1e3, 1e-3))
    del data["mass_properties"]
    _write_yaml(tmp_path / "body.yaml", data)
    got = ri.load_reduced(tmp_path / "body.yaml")
    assert_same_body(got, body)


def test_bundle_mm_kg_ms_kn(tmp_path, body):
    """mm-kg-ms-kN: energies in kN mm = J; u_mm = D u_m (D = 1000 on translations), so
    K_file = D^-1 K D^-1; velocities in mm/ms = m/s for translations but rotations and modal
    rates per ms are 1e-3 of those per s (S), so M_file = S^-1 M S^-1."""
    d = np.ones(body.n_dof)
    s = np.full(body.n_dof, 1e-3)
    for i in range(2):
        d[6 * i: 6 * i + 3] = 1000.0
        s[6 * i: 6 * i + 3] = 1.0
    k = body.K / np.outer(d, d)
    m = body.M / np.outer(s, s)
    np.savez(tmp_path / "m.npz", K=k, M=m)
    data = _manifest(body, "m.npz", "m.npz", units="mm-kg-ms-kN", scale=(1e3, 1.0))
    _write_yaml(tmp_path / "body.yaml", data)
    assert_same_body(ri.load_reduced(tmp_path / "body.yaml"), body)


@pytest.mark.parametrize("matrices,manifest", [("npz", "yaml"), ("mtx", "json")])
def test_write_bundle_round_trip(tmp_path, body, matrices, manifest):
    pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0.0]])
    with_surface = ReducedBody(**{**body.__dict__, "surface": (pts, np.array([[0, 1, 2]]))})
    path = ri.write_bundle(with_surface, tmp_path / "out", matrices=matrices,
                           manifest=manifest)
    got = ri.load_reduced(path)
    assert_same_body(got, body)
    np.testing.assert_array_equal(got.modal_damping, body.modal_damping)
    np.testing.assert_array_equal(got.surface[0], pts)
    np.testing.assert_array_equal(got.surface[1], [[0, 1, 2]])
    if matrices == "npz":
        np.testing.assert_array_equal(got.K, body.K)
        np.testing.assert_array_equal(got.M, body.M)


def test_bundle_three_dof_nodes_mm(tmp_path):
    """3 DOF per node: a spring tetrahedron with lumped masses, all nodes interface nodes."""
    x = np.array([[0, 0, 0], [400, 0, 0], [0, 300, 0], [100, 100, 500.0]])  # mm
    n = len(x)
    k = np.zeros((3 * n, 3 * n))
    for a in range(n):
        for b in range(a + 1, n):
            e = (x[b] - x[a]) / np.linalg.norm(x[b] - x[a])
            kk = 2.0e5 * np.outer(e, e)  # N/mm
            for p, q, s in ((a, a, 1), (b, b, 1), (a, b, -1), (b, a, -1)):
                k[3 * p: 3 * p + 3, 3 * q: 3 * q + 3] += s * kk
    masses = np.array([0.01, 0.02, 0.015, 0.005])  # t
    m = np.diag(np.repeat(masses, 3))
    sio.mmwrite(tmp_path / "K.mtx", k, symmetry="symmetric", precision=17)
    sio.mmwrite(tmp_path / "M.mtx", m, symmetry="symmetric", precision=17)
    data = {"format": "machdyn-reduced-1", "units": "mm-t-s", "dofs_per_node": 3,
            "n_modes": 0, "nodes": [{"id": i + 1, "xyz": list(map(float, p))}
                                    for i, p in enumerate(x)],
            "stiffness": "K.mtx", "mass": "M.mtx", "mass_properties": {"mass": 0.05}}
    _write_yaml(tmp_path / "body.yaml", data)
    got = ri.load_reduced(tmp_path / "body.yaml")
    assert got.mass == pytest.approx(50.0)
    np.testing.assert_allclose(got.nodes, x / 1000)
    centre = (masses[:, None] * x).sum(0) / masses.sum() / 1000
    np.testing.assert_allclose(got.centre, centre, atol=1e-12)
    # elastic frequencies: N/mm over t is 1e3 N/m over 1e3 kg, so K/M keeps its value
    lam_file = sla.eigh(k, m, eigvals_only=True)[6:]
    lam = sla.eigh(got.K, got.M, eigvals_only=True)[6:]
    np.testing.assert_allclose(lam, lam_file, rtol=1e-9)


# -------------------------------------------------------------------------- Nastran
SPOINTS = (1001, 1002, 1003, 1004)
GRIDS = (10, 5000)  # the scalar points sit between the grids in Nastran's order


def nastran_order():
    """Nastran's a-set order (ascending ids) as indices into machdyn's order."""
    labels = sorted([(g, c) for g in GRIDS for c in range(1, 7)] + [(s, 0) for s in SPOINTS])
    mine = [(g, c) for g in GRIDS for c in range(1, 7)] + [(s, 0) for s in SPOINTS]
    return np.array([mine.index(lab) for lab in labels])


def asm_text(body, cd_rotation=None):
    """Boundary GRID and SPOINT cards (as in the .asm file of an external superelement)."""
    from pyNastran.bdf.field_writer_16 import print_card_16

    out = "$ boundary grids of the test body\n"
    if cd_rotation is not None:
        origin, beta = cd_rotation
        a, bpt, cpt = origin, origin + beta[2], origin + beta[0]
        out += print_card_16(["CORD2R", 7, 0, *a, *bpt, *cpt])
    for i, (g, x) in enumerate(zip(GRIDS, body.nodes)):
        if cd_rotation is not None and i == 1:
            origin, beta = cd_rotation
            out += print_card_16(["GRID", g, 7, *(beta @ (x - origin)), 7])
        else:
            out += print_card_16(["GRID", g, 0, *x])
    out += f"SPOINT  {SPOINTS[0]:>8}    THRU{SPOINTS[-1]:>8}\n"
    return out


@pytest.mark.nastran
def test_op4_text_with_asm(tmp_path, body):
    from pyNastran.op4.op4 import write_op4

    p = nastran_order()
    write_op4(str(tmp_path / "se.op4"), {"KAAX": (6, body.K[np.ix_(p, p)]),
                                         "MAAX": (6, sp.coo_matrix(body.M[np.ix_(p, p)]))},
              is_binary=False, precision="double")
    (tmp_path / "se.asm").write_text(asm_text(body))
    got = ri.load_reduced(tmp_path / "se.op4")
    assert_same_body(got, body, ids=GRIDS, sets=False)


def fortran_record(payload: bytes) -> bytes:
    return struct.pack("<i", len(payload)) + payload + struct.pack("<i", len(payload))


def write_binary_op4(path, matrices):
    """Binary OUTPUT4 (little-endian Fortran records, double precision, dense columns):
    a header (ncol, nrow, form, type, name), one record per non-null column (column, first
    row, words, values), and the closing record of column ncol + 1. Written here because
    pyNastran 1.4's binary OP4 writer produces files its own reader cannot read."""
    out = b""
    for name, (form, a) in matrices.items():
        nr, nc = a.shape
        out += fortran_record(struct.pack("<4i8s", nc, nr, form, 2, name.ljust(8).encode()))
        for j in range(nc):
            nz = np.nonzero(a[:, j])[0]
            if len(nz):
                i0, i1 = nz[0], nz[-1] + 1
                out += fortran_record(struct.pack("<3i", j + 1, i0 + 1, 2 * (i1 - i0))
                                      + a[i0:i1, j].astype("<f8").tobytes())
        out += fortran_record(struct.pack("<3i", nc + 1, 1, 2) + struct.pack("<d", 1.0))
    path.write_bytes(out)


@pytest.mark.nastran
def test_op4_binary_with_aset_bulk_mm(tmp_path, body):
    """Binary OP4 in mm-t-s, the DOF from ASET1/QSET1 cards in a bulk file given by name."""
    k, m = to_mm_t_s(body)
    p = nastran_order()
    write_binary_op4(tmp_path / "red.op4", {"KAA": (6, k[np.ix_(p, p)]),
                                            "MAA": (6, m[np.ix_(p, p)])})
    bulk = ("BEGIN BULK\n" + asm_text(ReducedBody(**{**body.__dict__,
                                                     "nodes": body.nodes * 1000}))
            + f"ASET1   123456  {GRIDS[0]:>8}{GRIDS[1]:>8}\n"
            + f"QSET1          0{SPOINTS[0]:>8}    THRU{SPOINTS[-1]:>8}\nENDDATA\n")
    (tmp_path / "geometry.bdf").write_text(bulk)
    got = ri.read_op4(tmp_path / "red.op4", bulk=tmp_path / "geometry.bdf", units="mm-t-s")
    assert_same_body(got, body, ids=GRIDS, sets=False)


@pytest.mark.nastran
def test_op4_through_a_manifest_with_dof_order(tmp_path, body):
    """Rows in any order, named one by one by dof_order ([id, component], 0: a mode)."""
    mine = [(g, c) for g in IDS for c in range(1, 7)] + [(s, 0) for s in SPOINTS]
    p = np.random.default_rng(7).permutation(body.n_dof)
    write_binary_op4(tmp_path / "red.op4", {"KAAX": (6, body.K[np.ix_(p, p)]),
                                            "MAAX": (6, body.M[np.ix_(p, p)])})
    data = _manifest(body, "red.op4", "red.op4:MAAX",
                     dof_order=[list(mine[i]) for i in p])
    del data["n_modes"]
    _write_yaml(tmp_path / "body.yaml", data)
    assert_same_body(ri.load_reduced(tmp_path / "body.yaml"), body)


def _large(value, style) -> str:
    """A 16-character large-field real: ``"D"`` as EXTSEOUT(DMIGPCH) punches it (10
    digits, D exponent), ``"max"`` with as many digits as 16 characters hold (Nastran reads
    ``-1.23456789012+5``, an exponent without its letter)."""
    if style == "D":
        return f"{value:16.9E}".replace("E", "D")
    for digits in range(14, 0, -1):
        mant, exp = f"{value:.{digits}e}".split("e")
        text = f"{mant}{int(exp):+d}"
        if len(text) <= 16:
            return f"{text:>16}"
    raise ValueError(value)


def dmig_cards(name, a, labels, large="max"):
    """DMIG cards of the symmetric matrix ``a`` (IFO=6, upper triangle by columns) whose
    rows are ``labels`` (grid, component): large fixed field as EXTSEOUT(DMIGPCH) punches
    them (``large`` the style of :func:`_large`), or free field (``large=False``) with full
    precision."""
    out = f"{'DMIG':<8}{name:<8}{0:>8}{6:>8}{2:>8}{0:>8}\n"
    for j, (gj, cj) in enumerate(labels):
        rows = [(i, a[i, j]) for i in range(j + 1) if a[i, j] != 0.0]
        if not rows:
            continue
        if large:
            out += f"{'DMIG*':<8}{name:<16}{gj:>16}{cj:>16}\n"
            for i, v in rows:
                out += f"{'*':<8}{labels[i][0]:>16}{labels[i][1]:>16}{_large(v, large)}\n"
        else:
            fields = [f"DMIG,{name},{gj},{cj},"]
            for i, v in rows:
                g, c = labels[i]
                fields.append(f",{g},{c},{v!r},")
            # free field: the first line holds one entry, each continuation line two
            text = fields[0] + fields[1]
            for k in range(2, len(fields), 2):
                text += "\n" + "".join(fields[k:k + 2])
            out += text + "\n"
    return out


def machdyn_labels(ids=GRIDS):
    return [(g, c) for g in ids for c in range(1, 7)] + [(s, 0) for s in SPOINTS]


@pytest.mark.nastran
@pytest.mark.parametrize("large,rtol", [("max", 1e-9), (False, 1e-9), ("D", 5e-8)])
def test_punch_dmig(tmp_path, body, large, rtol):
    """Large fixed field and free field to 1e-9; Nastran's own 10-digit D format carries
    entries to 5e-10, which the frequencies see as about 1.5e-8."""
    labels = machdyn_labels()
    text = ("$ EXTSEOUT(DMIGPCH) style punch\n" + asm_text(body)
            + dmig_cards("KAAX", body.K, labels, large) + dmig_cards("MAAX", body.M, labels,
                                                                     large))
    (tmp_path / "se.pch").write_text(text)
    got = ri.load_reduced(tmp_path / "se.pch")
    f_ref, f_got = clamped_hz(body.K, body.M), clamped_hz(got.K, got.M)
    np.testing.assert_allclose(f_got, f_ref, rtol=rtol)
    assert got.node_ids == GRIDS and got.n_modes == N_MODES
    np.testing.assert_allclose(got.nodes, body.nodes, atol=1e-9)
    assert got.mass == pytest.approx(body.mass, rel=1e-8)


@pytest.mark.nastran
def test_dmig_grids_from_the_asm_file_and_a_whole_input_deck(tmp_path, body):
    """DMIG in x.pch with the GRID cards in x.asm next to it; and DMIG inside a whole
    Nastran input file (executive and case control, BEGIN BULK)."""
    labels = machdyn_labels()
    cards = dmig_cards("KAAX", body.K, labels, False) + dmig_cards("MAAX", body.M, labels,
                                                                   False)
    (tmp_path / "x.pch").write_text(cards)
    (tmp_path / "x.asm").write_text(asm_text(body))
    got = ri.load_reduced(tmp_path / "x.pch")
    np.testing.assert_allclose(clamped_hz(got.K, got.M), clamped_hz(body.K, body.M),
                               rtol=1e-9)
    np.testing.assert_allclose(got.nodes, body.nodes, atol=1e-9)
    deck = "SOL 103\nCEND\nBEGIN BULK\n" + asm_text(body) + cards + "ENDDATA\n"
    (tmp_path / "deck.bdf").write_text(deck)
    got = ri.load_reduced(tmp_path / "deck.bdf")
    np.testing.assert_allclose(clamped_hz(got.K, got.M), clamped_hz(body.K, body.M),
                               rtol=1e-9)


def rotation(axis, angle):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


@pytest.mark.nastran
def test_punch_dmig_grid_in_a_rotated_system(tmp_path, body):
    """A grid with CP = CD = a rotated CORD2R: its position and its DOF are in that system;
    machdyn brings both to the basic frame (a wrong rotation would cost rigid-body energy)."""
    beta = rotation([0.3, -0.5, 0.8], 0.7)  # rows: the system's axes in basic
    origin = np.array([0.5, 0.2, -0.1])
    b = np.eye(body.n_dof)
    b[6:9, 6:9] = beta
    b[9:12, 9:12] = beta
    k_cd, m_cd = b @ body.K @ b.T, b @ body.M @ b.T
    labels = machdyn_labels()
    text = (asm_text(body, (origin, beta)) + dmig_cards("KAAX", k_cd, labels, False)
            + dmig_cards("MAAX", m_cd, labels, False))
    (tmp_path / "se.pch").write_text(text)
    got = ri.load_reduced(tmp_path / "se.pch")
    np.testing.assert_allclose(clamped_hz(got.K, got.M), clamped_hz(body.K, body.M),
                               rtol=1e-9)
    np.testing.assert_allclose(got.nodes, body.nodes, atol=1e-9)
    np.testing.assert_allclose(got.K, body.K, atol=1e-7 * np.abs(body.K).max())


@pytest.mark.nastran
def test_dmig_through_a_manifest_mm_with_sets(tmp_path, body):
    """A DMIG punch without GRID cards; the manifest gives nodes (in its own order: the
    second grid first), units and sets."""
    k, m = to_mm_t_s(body)
    labels = machdyn_labels(IDS)
    (tmp_path / "kaax.pch").write_text(dmig_cards("KAAX", k, labels, False)
                                       + dmig_cards("MAAX", m, labels, False))
    data = _manifest(body, "kaax.pch:KAAX", "kaax.pch:MAAX", units="mm-t-s",
                     scale=(1e3, 1e-3))
    data["nodes"] = data["nodes"][::-1]
    _write_yaml(tmp_path / "body.yaml", data)
    got = ri.load_reduced(tmp_path / "body.yaml")
    assert got.node_ids == (202, 101)
    assert got.node_sets == {"ends": (1, 0), "left": (1,)}
    swap = np.r_[6:12, 0:6, 12:16]
    np.testing.assert_allclose(clamped_hz(got.K[np.ix_(swap, swap)], got.M[np.ix_(swap, swap)]),
                               clamped_hz(body.K, body.M), rtol=1e-9)


# --------------------------------------------------------------------------- Abaqus
def abaqus_lines(a, labels):
    """Abaqus *MATRIX INPUT lines (row node, row dof, column node, column dof, value),
    lower triangle, as *MATRIX OUTPUT, FORMAT=MATRIX INPUT writes a symmetric matrix."""
    out = []
    for j in range(len(labels)):
        for i in range(j, len(labels)):
            if a[i, j] != 0.0:
                out.append(f"{labels[i][0]},{labels[i][1]}, {labels[j][0]},{labels[j][1]}, "
                           f"{a[i, j]:.17e}")
    return "\n".join(out) + "\n"


def test_abaqus_matrix_input(tmp_path, body):
    """The modal coordinates under a node that is not an interface node (here 900000,
    dof 1-4); the interface nodes in the manifest."""
    labels = [(g, c) for g in IDS for c in range(1, 7)] + [(900000, c) for c in range(1, 5)]
    (tmp_path / "job_STIF2.mtx").write_text(abaqus_lines(body.K, labels))
    (tmp_path / "job_MASS2.mtx").write_text("** mass\n" + abaqus_lines(body.M, labels))
    _write_yaml(tmp_path / "body.yaml", _manifest(body, "job_STIF2.mtx", "job_MASS2.mtx"))
    assert_same_body(ri.load_reduced(tmp_path / "body.yaml"), body)


# ------------------------------------------------------------------------- units
def test_units():
    u = ri.parse_units({"length": "mm", "mass": "t"})
    assert (u.length, u.mass, u.time, u.force) == (1e-3, 1e3, 1.0, pytest.approx(1.0))
    u = ri.parse_units("mm-kg-ms-kN")
    assert u.force == 1e3 and u.mass == 1.0
    u = ri.parse_units({"length": "in", "force": "lbf"})  # mass derived: lbf s^2/in
    assert u.mass == pytest.approx(175.126835, rel=1e-8)
    assert ri.parse_units(None).is_si and ri.parse_units("SI").is_si


# ---------------------------------------------------------------------- bad files
@pytest.fixture
def bundle(tmp_path, body):
    """A good SI bundle (K.npy, M.npy) and a function that rewrites its manifest."""
    np.save(tmp_path / "K.npy", body.K)
    np.save(tmp_path / "M.npy", body.M)
    base = _manifest(body, "K.npy", "M.npy")

    def write(**changes):
        data = json.loads(json.dumps(base))
        for key, value in changes.items():
            if value is None:
                data.pop(key, None)
            else:
                data[key] = value
        return _write_yaml(tmp_path / "body.yaml", data)

    write()
    return write


def fails(path, *words):
    with pytest.raises(ModelError) as exc:
        ri.load_reduced(path)
    msg = str(exc.value)
    for w in words:
        assert w in msg, msg
    return msg


def test_good_bundle_fixture_loads(bundle):
    ri.load_reduced(bundle())


def test_missing_manifest(tmp_path):
    fails(tmp_path / "nope.yaml", "nope.yaml", "does not exist")


def test_missing_matrix_file(bundle):
    fails(bundle(mass="Mass.npy"), "Mass.npy", "mass matrix file does not exist", "body.yaml")


def test_wrong_shape_node_count(bundle, body):
    nodes = [{"id": 300 + i, "xyz": [0.1 * i, 0, 0]} for i in range(11)]
    msg = fails(bundle(nodes=nodes, node_sets=None), "K.npy", "K is 16x16",
                "11 nodes x 6 DOF + 4 modes = 70")
    assert "n_modes" in msg


def test_wrong_n_modes(bundle):
    fails(bundle(n_modes=3), "K.npy", "6 DOF + 3 modes = 15")


def test_not_square(tmp_path, bundle):
    np.save(tmp_path / "K.npy", np.zeros((16, 15)))
    fails(bundle(), "K.npy", "not a square matrix")


def test_unsymmetric(tmp_path, bundle, body):
    k = body.K.copy()
    k[0, 13] += 1e-3 * np.abs(k).max()
    np.save(tmp_path / "K.npy", k)
    fails(bundle(), "K.npy", "K is not symmetric", "K[0, 13]")


def test_not_positive_semidefinite(tmp_path, bundle, body):
    k = body.K.copy()
    k[14, 14] = -k[14, 14]  # a modal stiffness made negative
    np.save(tmp_path / "K.npy", k)
    fails(bundle(), "K.npy", "K is not positive semi-definite", "smallest eigenvalue")


def test_mass_not_positive_semidefinite(tmp_path, bundle, body):
    m = body.M.copy()
    m[15, 15] = -m[15, 15]
    np.save(tmp_path / "M.npy", m)
    fails(bundle(), "M.npy", "M is not positive semi-definite")


def test_non_finite(tmp_path, bundle, body):
    k = body.K.copy()
    k[3, 3] = np.nan
    np.save(tmp_path / "K.npy", k)
    fails(bundle(), "K.npy", "not finite", "row 4, column 4")


def test_dof_order_mismatch_nodes_swapped(bundle, body):
    """The nodes listed in the wrong order: a rigid rotation now strains the body."""
    nodes = [{"id": 202, "xyz": body.nodes[0].tolist()},
             {"id": 101, "xyz": body.nodes[1].tolist()}]
    fails(bundle(nodes=[nodes[1] | {"id": 101}, nodes[0] | {"id": 202}],
                 mass_properties=None), "body.yaml", "K.npy", "rigid-body motion",
          "DOF order do not match")


def test_dof_order_mismatch_rotations_first(tmp_path, bundle, body):
    p = np.r_[3:6, 0:3, 9:12, 6:9, 12:16]  # rx ry rz ux uy uz: not machdyn's order
    np.save(tmp_path / "K.npy", body.K[np.ix_(p, p)])
    np.save(tmp_path / "M.npy", body.M[np.ix_(p, p)])
    fails(bundle(), "M.npy", "DOF order")


def test_node_set_with_a_node_that_is_not_an_interface_node(bundle):
    msg = fails(bundle(node_sets={"rail_left": [101, 17]}), "body.yaml",
                "node_sets.rail_left[1]", "node 17 is not an interface node", "101, 202")
    assert "body.yaml:" in msg  # with the line


def test_rigid_body_mass_disagrees(bundle, body):
    fails(bundle(mass_properties={"mass": body.mass * 1.1}), "body.yaml",
          "mass_properties.mass", "carries", f"{body.mass:.6g} kg")


def test_rigid_body_mass_in_other_units(bundle, body):
    fails(bundle(mass_properties={"mass": body.mass / 1000}), "body.yaml",
          "mass_properties.mass", "units")


def test_centre_and_inertia_disagree(bundle, body):
    fails(bundle(mass_properties={"centre": [0.0, 0.0, 0.0]}), "mass_properties.centre")
    fails(bundle(mass_properties={"inertia": (2 * body.inertia).tolist()}),
          "mass_properties.inertia")


def test_unknown_units(bundle):
    fails(bundle(units={"length": "furlong", "mass": "kg"}), "body.yaml", "units",
          "unknown unit 'furlong'")
    fails(bundle(units="mm-stone-s"), "body.yaml", "unknown unit 'stone'")


def test_inconsistent_units(bundle):
    fails(bundle(units={"length": "mm", "mass": "kg", "force": "N"}), "units",
          "not consistent")


def test_manifest_field_errors(bundle):
    fails(bundle(format="machdyn-reduced-9"), "body.yaml", "format", "machdyn-reduced-1")
    fails(bundle(node_set={"a": [101]}), "body.yaml", "node_set", "unknown field")
    fails(bundle(dofs_per_node=4), "dofs_per_node", "6 (ux uy uz rx ry rz) or 3")
    fails(bundle(modal_damping=[0.01, 0.02]), "modal_damping", "2 damping ratios", "4 modes")


def test_not_yaml(tmp_path):
    (tmp_path / "body.yaml").write_text("format: [machdyn\nnodes: 3\n")
    fails(tmp_path / "body.yaml", "body.yaml", "not valid YAML")


def test_not_json(tmp_path):
    (tmp_path / "body.json").write_text('{"format": "machdyn-reduced-1",\n "nodes": [1,]}')
    fails(tmp_path / "body.json", "body.json:2", "not valid JSON")


def test_interface_node_without_entries(tmp_path, body):
    labels = [(g, c) for g in IDS for c in range(1, 7)] + [(900000, c) for c in range(1, 5)]
    (tmp_path / "k.mtx").write_text(abaqus_lines(body.K, labels))
    (tmp_path / "m.mtx").write_text(abaqus_lines(body.M, labels))
    data = _manifest(body, "k.mtx", "m.mtx")
    data["nodes"].append({"id": 303, "xyz": [0.0, 0.0, 0.0]})
    _write_yaml(tmp_path / "body.yaml", data)
    fails(tmp_path / "body.yaml", "body.yaml", "interface node 303 has no entry",
          "101, 202")


def test_unknown_format(tmp_path):
    (tmp_path / "body.xyz").write_text("hello\n")
    fails(tmp_path / "body.xyz", "body.xyz", "unknown reduced-body format")
    np.save(tmp_path / "K.npy", np.eye(3))
    fails(tmp_path / "K.npy", "K.npy", "write a manifest")


def test_unknown_matrix_file_type(bundle, tmp_path):
    (tmp_path / "K.xls").write_text("x")
    fails(bundle(stiffness="K.xls"), "K.xls", "unknown matrix file type")


def test_npz_without_the_named_array(tmp_path, bundle, body):
    np.savez(tmp_path / "m.npz", K=body.K)
    fails(bundle(stiffness="m.npz:KAA", mass="m.npz"), "m.npz", "no array 'KAA'", "K")


def _punch(tmp_path, body, k_cards=None, m_cards=None):
    labels = machdyn_labels()
    text = (asm_text(body) + (k_cards or dmig_cards("KAAX", body.K, labels, False))
            + (m_cards or dmig_cards("MAAX", body.M, labels, False)))
    (tmp_path / "se.pch").write_text(text)
    return tmp_path / "se.pch"


@pytest.mark.nastran
def test_dmig_component_that_does_not_exist(tmp_path, body):
    labels = machdyn_labels()
    bad = dmig_cards("KAAX", body.K, labels, "D").replace(
        f"{10:>16}{3:>16}\n", f"{10:>16}{7:>16}\n", 1)
    fails(_punch(tmp_path, body, k_cards=bad), "se.pch", "component", "does not exist")


@pytest.mark.nastran
def test_dmig_grid_component_zero(tmp_path, body):
    labels = machdyn_labels()
    labels[5] = (10, 0)  # grid 10 "component 0"
    fails(_punch(tmp_path, body, k_cards=dmig_cards("KAAX", body.K, labels, False)),
          "se.pch", "point 10 has component 0")


@pytest.mark.nastran
def test_dmig_grid_without_its_rotations(tmp_path, body):
    keep = np.r_[0:9, 12:16]  # grid 5000 without components 4-6
    k, m = np.zeros_like(body.K), np.zeros_like(body.M)
    k[np.ix_(keep, keep)] = body.K[np.ix_(keep, keep)]
    m[np.ix_(keep, keep)] = body.M[np.ix_(keep, keep)]
    labels = machdyn_labels()
    path = _punch(tmp_path, body, k_cards=dmig_cards("KAAX", k, labels, False),
                  m_cards=dmig_cards("MAAX", m, labels, False))
    fails(path, "se.pch", "grid 5000 has components 1, 2, 3", "all of 1-6")


@pytest.mark.nastran
def test_dmig_matrix_missing(tmp_path, body):
    labels = machdyn_labels()
    path = _punch(tmp_path, body, m_cards=dmig_cards("MXX", body.M, labels, False))
    fails(path, "se.pch", "no mass matrix named MAAX or MAA or MAX", "KAAX, MXX")


@pytest.mark.nastran
def test_dmig_mirror_entries_disagree(tmp_path, body):
    labels = machdyn_labels()
    extra = f"DMIG,KAAX,{GRIDS[0]},1,,{GRIDS[1]},2,{body.K[0, 7] + 1e3!r}\n"  # the mirror
    cards = dmig_cards("KAAX", body.K, labels, False) + extra
    fails(_punch(tmp_path, body, k_cards=cards), "se.pch", "KAAX is not symmetric",
          "(10, 1)")


@pytest.mark.nastran
def test_dmig_with_a_grid_not_in_the_manifest(tmp_path, body):
    labels = machdyn_labels(IDS)
    (tmp_path / "m.pch").write_text(dmig_cards("KAAX", body.K, labels, False)
                                    + dmig_cards("MAAX", body.M, labels, False))
    data = _manifest(body, "m.pch", "m.pch")
    data["nodes"] = data["nodes"][:1]
    data["node_sets"] = {}
    _write_yaml(tmp_path / "body.yaml", data)
    fails(tmp_path / "body.yaml", "body.yaml", "grid 202", "not one of the interface nodes")
    data = _manifest(body, "m.pch", "m.pch", n_modes=5)
    _write_yaml(tmp_path / "body.yaml", data)
    fails(tmp_path / "body.yaml", "n_modes is 5", "4 modal coordinates")
    data = _manifest(body, "m.pch", "m.pch", dofs_per_node=3)
    _write_yaml(tmp_path / "body.yaml", data)
    fails(tmp_path / "body.yaml", "component 4", "dofs_per_node is 3")


@pytest.mark.nastran
def test_dmig_without_grid_cards(tmp_path, body):
    labels = machdyn_labels()
    (tmp_path / "se.pch").write_text(dmig_cards("KAAX", body.K, labels, False)
                                     + dmig_cards("MAAX", body.M, labels, False))
    fails(tmp_path / "se.pch", "se.pch", "grid 10 has no GRID card")


@pytest.mark.nastran
def test_op4_without_bulk_data(tmp_path, body):
    write_binary_op4(tmp_path / "x.op4", {"KAA": (6, body.K), "MAA": (6, body.M)})
    fails(tmp_path / "x.op4", "x.op4", "not which DOF each row is")


@pytest.mark.nastran
def test_op4_rows_do_not_match_the_aset(tmp_path, body):
    write_binary_op4(tmp_path / "x.op4", {"KAA": (6, body.K[:15, :15]),
                                          "MAA": (6, body.M[:15, :15])})
    (tmp_path / "x.asm").write_text(asm_text(body))
    fails(tmp_path / "x.op4", "x.op4", "KAA is 15x15", "16 DOF")


def test_op4_not_an_op4(tmp_path):
    (tmp_path / "x.op4").write_bytes(b"\x18\x00\x00\x00garbage")
    fails(tmp_path / "x.op4", "x.op4", "OP4")


def test_abaqus_coordinate_format(tmp_path, body):
    (tmp_path / "job_STIF1.mtx").write_text("1,1,2.0\n")
    (tmp_path / "job_MASS1.mtx").write_text("1,1,1,1,2.0\n")
    _write_yaml(tmp_path / "body.yaml", _manifest(body, "job_STIF1.mtx", "job_MASS1.mtx"))
    fails(tmp_path / "body.yaml", "job_STIF1.mtx:1", "FORMAT=COORDINATE")


def test_abaqus_entry_given_twice(tmp_path, body):
    labels = [(g, c) for g in IDS for c in range(1, 7)] + [(900000, c) for c in range(1, 5)]
    text = abaqus_lines(body.K, labels)
    (tmp_path / "k.mtx").write_text(text + text.splitlines()[3] + "\n")
    (tmp_path / "m.mtx").write_text(abaqus_lines(body.M, labels))
    _write_yaml(tmp_path / "body.yaml", _manifest(body, "k.mtx", "m.mtx"))
    fails(tmp_path / "body.yaml", "k.mtx", "given twice")


def test_write_bundle_refuses_a_foreign_folder(tmp_path, body):
    (tmp_path / "mine.txt").write_text("keep me")
    with pytest.raises(machdyn.MachdynError, match="not written by machdyn"):
        ri.write_bundle(body, tmp_path)
    assert (tmp_path / "mine.txt").read_text() == "keep me"


# ------------------------------------------------- bad input: limits, special files, scale
# (issue 19, item 6: each of these crashed, hung, allocated gigabytes or was accepted)
def test_manifest_nested_deeper_than_the_limit(tmp_path, bundle):
    """A manifest nested thousands of levels deep gave a RecursionError; 70 levels and 5,000
    levels, YAML and JSON, are refused at the line, before anything is built."""
    text = (tmp_path / "body.yaml").read_text()
    for depth in (70, 5000):
        deep = "[" * depth + "]" * depth
        (tmp_path / "deep.yaml").write_text(f"description: {deep}\n" + text)
        fails(tmp_path / "deep.yaml", "deep.yaml:1", "nested deeper than 64 levels")
        data = yaml.safe_load(text) | {"description": "x"}
        (tmp_path / "deep.json").write_text(
            json.dumps(data, indent=1).replace('"x"', deep))
        fails(tmp_path / "deep.json", "deep.json:", "nested deeper than 64 levels")


def test_manifest_alias_bomb(tmp_path, bundle):
    """Nine levels of ten aliases each (1e9 values once expanded) are refused while the
    manifest is composed, not walked or built."""
    bomb = ["l0: &l0 [a, a, a, a, a, a, a, a, a, a]"]
    bomb += [f"l{k}: &l{k} [" + ", ".join([f"*l{k - 1}"] * 10) + "]" for k in range(1, 9)]
    (tmp_path / "bomb.yaml").write_text("\n".join(bomb) + "\ndescription: *l8\n"
                                        + (tmp_path / "body.yaml").read_text())
    fails(tmp_path / "bomb.yaml", "bomb.yaml:", "more than 250,000 values once aliases")


def test_octal_and_base_60_integers_are_refused(tmp_path, bundle, body):
    """YAML 1.1 reads ``id: 010`` as node 8 and ``1:40`` as 100; both were accepted."""
    good = (tmp_path / "body.yaml").read_text()
    assert "id: 101" in good
    for text in ("id: 0101", "id: 1:41"):
        (tmp_path / "body.yaml").write_text(good.replace("id: 101", text, 1))
        line = good.splitlines().index(next(x for x in good.splitlines() if "id: 101" in x))
        fails(tmp_path / "body.yaml", f"body.yaml:{line + 1}:", text.split()[1],
              "octal (010 is 8)")
    (tmp_path / "body.yaml").write_text(good.replace("n_modes: 4", "n_modes: 04"))
    fails(tmp_path / "body.yaml", "body.yaml:", "04: YAML 1.1 reads this integer as octal")
    (tmp_path / "body.yaml").write_text(good)
    assert ri.load_reduced(tmp_path / "body.yaml").node_ids == IDS


def _peak_bytes(fn) -> int:
    """Peak of the memory numpy and Python allocate (tracemalloc) while ``fn`` runs."""
    import tracemalloc

    tracemalloc.start()
    try:
        fn()
    finally:
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    return peak


def _refused_cheaply(path, *words):
    peak = _peak_bytes(lambda: fails(path, *words))
    assert peak < 50e6, f"{peak / 1e6:.0f} MB allocated before the refusal"


def test_matrix_market_header_beyond_the_dof_limit(tmp_path, bundle, body):
    """A Matrix Market header of 19,999 rows with one entry allocated the dense 19,999^2
    matrix (2.98 GiB) before the size was compared; now the header is checked first."""
    sio.mmwrite(tmp_path / "M.mtx", body.M)
    (tmp_path / "K.mtx").write_text("%%MatrixMarket matrix coordinate real symmetric\n"
                                    "19999 19999 1\n1 1 1.0\n")
    _refused_cheaply(bundle(stiffness="K.mtx", mass="M.mtx"), "K.mtx", "19,999x19,999",
                     f"more than the {ri.MAX_DOF:,} DOF")
    (tmp_path / "K.mtx").write_text("%%MatrixMarket matrix coordinate real general\n"
                                    "16 16 1000000000\n1 1 1.0\n")
    fails(bundle(stiffness="K.mtx", mass="M.mtx"), "K.mtx", "1,000,000,000 entries",
          "at most 256")


def test_arrays_beyond_the_dof_limit_are_refused_from_their_header(tmp_path, bundle, body):
    """.npy (its header, memory-mapped), .npz (the member's header) and a sparse
    identity of 8,000 DOF, the case that ran past 150 s in `check`: refused before their
    data are read."""
    n = ri.MAX_DOF + 1
    np.lib.format.open_memmap(tmp_path / "big.npy", mode="w+", dtype=float, shape=(n, n))
    _refused_cheaply(bundle(stiffness="big.npy"), "big.npy", f"{n:,}x{n:,}",
                     f"more than the {ri.MAX_DOF:,} DOF")
    np.savez_compressed(tmp_path / "big.npz", K=np.zeros((n, n)), M=body.M)
    _refused_cheaply(bundle(stiffness="big.npz:K", mass="big.npz:M"), "big.npz",
                     f"{n:,}x{n:,}")
    sp.save_npz(tmp_path / "eye.npz", sp.identity(8000, format="csr"))
    _refused_cheaply(bundle(stiffness="eye.npz"), "eye.npz", "8,000x8,000")
    sio.mmwrite(tmp_path / "eye.mtx", sp.identity(8000, format="coo"))
    _refused_cheaply(bundle(stiffness="eye.mtx", mass="eye.mtx"), "eye.mtx", "8,000x8,000")


def test_labelled_matrices_beyond_the_dof_limit(tmp_path, body):
    """An Abaqus matrix with more distinct (node, dof) labels than the limit is refused
    before the dense matrix is assembled."""
    n = ri.MAX_DOF + 6
    (tmp_path / "k.mtx").write_text("".join(f"{1000 + i // 6}, {i % 6 + 1}, {1000 + i // 6}, "
                                            f"{i % 6 + 1}, 1.0\n" for i in range(n)))
    (tmp_path / "m.mtx").write_text(abaqus_lines(body.M, machdyn_labels(IDS)))
    _write_yaml(tmp_path / "body.yaml", _manifest(body, "k.mtx", "m.mtx"))
    _refused_cheaply(tmp_path / "body.yaml", "body.yaml", f"{n + body.n_dof:,} distinct rows",
                     f"more than the {ri.MAX_DOF:,} DOF")


def _unblock_later(fifo, seconds=3.0):
    """A thread that, on the code before the fix (which opened a FIFO and waited for a
    writer for good), opens the FIFO's write end after ``seconds`` and closes it again and
    again for 20 s, so that such a test fails instead of hanging."""
    import os
    import threading
    import time

    def writer():
        time.sleep(seconds)
        end = time.monotonic() + 20
        while time.monotonic() < end:  # every open of it, while the test may still run
            try:
                os.close(os.open(fifo, os.O_WRONLY | os.O_NONBLOCK))
            except OSError:  # no reader: nobody waits on it
                pass
            time.sleep(0.05)

    threading.Thread(target=writer, daemon=True).start()


@pytest.mark.skipif(not hasattr(__import__("os"), "mkfifo"), reason="needs FIFOs")
def test_fifos_in_place_of_the_files_are_refused(tmp_path, bundle):
    import os

    os.mkfifo(tmp_path / "K.mtx")
    _unblock_later(tmp_path / "K.mtx")
    fails(bundle(stiffness="K.mtx"), "K.mtx", "is a FIFO (named pipe), not a regular file",
          "'stiffness' at")
    os.mkfifo(tmp_path / "fifo.yaml")
    _unblock_later(tmp_path / "fifo.yaml")
    fails(tmp_path / "fifo.yaml", "fifo.yaml", "is a FIFO")
    os.mkfifo(tmp_path / "body")  # no extension: load_reduced would read its head
    _unblock_later(tmp_path / "body")
    fails(tmp_path / "body", "body", "is a FIFO")
    if os.path.exists("/dev/zero"):
        fails(bundle(mass="/dev/zero"), "/dev/zero", "is a device, not a regular file")


@pytest.mark.parametrize("which, factor, words", [
    ("K", 1e-300, "the largest entry of K is"), ("K", 1e-45, "the largest entry of K is"),
    ("M", 1e-300, "the largest entry of M is"), ("K", 1e40, "beyond ±1e+30"),
    ("M", 1e300, "beyond ±1e+30"),
])
def test_matrices_scaled_beyond_the_limits_of_numbers(tmp_path, bundle, body, which, factor,
                                                      words):
    """K or M scaled by 1e±300 were accepted (docs/model-format.md section 16 bounds every
    number to 1e-30 ... 1e30); a stiffness of 1e-300 then leaked numpy's overflow warnings
    from the FRF. Refused at the file, with no warning on the way."""
    import warnings

    np.save(tmp_path / f"{which}.npy", getattr(body, which) * factor)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fails(bundle(mass_properties=None), f"{which}.npy", words)


def test_a_stiffness_of_1e_300_through_frf_is_refused_without_numpy_warnings(
        tmp_path, bundle, body, capsys):
    """The model-file path of the leak: `machdyn frf` on a machine whose modal body's K is
    scaled by 1e-300 printed numpy's 'overflow encountered in square' and exited 0."""
    from machdyn.cli import main

    np.save(tmp_path / "K.npy", body.K * 1e-300)
    bundle()
    machine = tmp_path / "machine.yaml"
    machine.write_text("machdyn: 1\ngravity: [0, 0, 0]\nbodies:\n"
                       "  col: {type: modal, bundle: body.yaml}\njoints:\n"
                       f"  - {{name: clamp, type: fixed, bodies: [ground, col], "
                       f"at: {body.nodes[0].tolist()}}}\n"
                       f"points:\n  tip: {{body: col, at: {body.nodes[1].tolist()}}}\n")
    assert main(["frf", str(machine), "--at", "tip", "--lines", "64"]) == 2
    err = capsys.readouterr().err
    assert "Warning" not in err and "Traceback" not in err
    assert "machine.yaml:4: bodies.col.bundle:" in err and "K.npy" in err
    assert "the largest entry of K is" in err


def test_zero_stiffness_is_refused(tmp_path, bundle, body):
    """K = 0 was accepted (and `modes` then failed with a TypeError); a modal coordinate
    without stiffness (its row of K zero) is a free motion inside the body."""
    np.save(tmp_path / "K.npy", np.zeros_like(body.K))
    fails(bundle(), "K.npy", "K is zero", "2 interface nodes and 4 modal coordinates")
    k = body.K.copy()
    k[13, :] = k[:, 13] = 0.0
    np.save(tmp_path / "K.npy", k)
    fails(bundle(), "K.npy", "modal coordinate 2 (row 14 of K) has no stiffness")
