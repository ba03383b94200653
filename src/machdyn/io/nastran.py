"""Nastran files for reduced bodies, read through pyNastran: DMIG matrices of punch and bulk
files, OUTPUT4 (OP4) matrices, and the GRID, SPOINT, ASET and QSET cards that say where the
interface points are and which DOF each row of an OP4 matrix is.

Everything here stays in the file's own units and frames; :mod:`machdyn.io.reduced_import`
orders the DOF, rotates grids with a displacement system (CD) to the basic frame, converts
units and checks the body. A *label* is ``(point id, component)``: components 1-6 of a GRID
are ``ux uy uz rx ry rz`` in its displacement system, a scalar point (SPOINT) has component 0.
"""

from __future__ import annotations

import io
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ModelError

#: Names tried, in this order, when no matrix name is given: KAAX and MAAX (MSC Nastran
#: EXTSEOUT(DMIGPCH)), KAA and MAA (the a-set data blocks, e.g. by OUTPUT4), KAX and MAX
#: (OptiStruct PARAM,EXTOUT,DMIGPCH with the default DMIGNAME AX).
STIFFNESS_NAMES = ("KAAX", "KAA", "KAX")
MASS_NAMES = ("MAAX", "MAA", "MAX")
#: Nastran bulk files looked for next to an OP4 or punch file (same name, these endings).
COMPANION_SUFFIXES = (".asm", ".pch", ".bdf", ".dat", ".blk", ".nas")


#: What to install for Nastran files: pyNastran is an extra, because pyNastran 1.4 requires
#: numpy < 2 and would hold every user on numpy 1.
EXTRA = "pip install 'machdyn[nastran]'"


def _pynastran(path, part: str):
    """pyNastran's reader module for ``part`` ("bdf" or "op4"), or a ModelError naming the
    file and the extra to install."""
    import importlib

    name = {"bdf": "pyNastran.bdf.bdf", "op4": "pyNastran.op4.op4"}[part]
    try:
        return importlib.import_module(name)
    except ImportError as exc:
        _fail(str(path), "reading Nastran files (punch DMIG, bulk data, OP4) needs pyNastran, "
                         f"which is not installed ({exc}); install it with {EXTRA} (it "
                         "requires numpy < 2), or give the matrices as a bundle of .npz or "
                         "Matrix Market files (docs/modal-bodies.md)")


@dataclass(frozen=True)
class Labelled:
    """A matrix given entry by entry with the label of its row and column.

    ``rows`` and ``cols`` are (k, 2) integer arrays of ``(point id, component)``,
    ``values`` the k entries. ``one_triangle`` says that an entry may stand for its mirror
    image too (a symmetric matrix given by one triangle); if both are given they must agree.
    ``kind`` names the kind of point for messages ("grid", "node").
    """

    name: str
    source: str
    rows: np.ndarray
    cols: np.ndarray
    values: np.ndarray
    one_triangle: bool
    kind: str = "grid"


@dataclass(frozen=True)
class Geometry:
    """What a Nastran bulk file says about its points.

    ``grids``: id -> position in the basic system (file length unit); ``cd``: id -> the 3x3
    rotation ``beta`` (rows: the displacement system's axes in basic) of grids whose
    displacement system is not basic; ``spoints``: scalar point ids; ``aset``: the labels of
    ASET/ASET1 and QSET/QSET1 cards, or None when the file has no such card.
    """

    grids: dict
    cd: dict
    spoints: frozenset
    aset: tuple | None
    source: str

    def merged(self, other: Geometry) -> Geometry:
        aset = self.aset if other.aset is None else (
            other.aset if self.aset is None else tuple(sorted(set(self.aset) | set(other.aset))))
        return Geometry({**other.grids, **self.grids}, {**other.cd, **self.cd},
                        self.spoints | other.spoints, aset,
                        f"{self.source} and {other.source}")


def _fail(where: str, msg: str):
    raise ModelError(f"{where}: {msg}")


def read_bulk(path: str | Path):
    """The pyNastran ``BDF`` of a punch file (bulk data only) or a whole input file."""
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            head = fh.read(1_000_000)
    except OSError as exc:
        _fail(str(path), f"cannot read the Nastran file: {exc.strerror or exc}")
    if b"\x00" in head:
        _fail(str(path), "is a binary file, not Nastran bulk data (DMIG, GRID cards) in text")
    BDF = _pynastran(path, "bdf").BDF  # noqa: N806  (pyNastran's class)

    upper = head.upper()
    source: object = str(path)
    punch = b"CEND" not in upper
    if punch and b"BEGIN BULK" in upper:  # bulk data only, under a BEGIN BULK line
        text = path.read_text(encoding="latin-1")
        start = re.search(r"^\s*BEGIN\s+BULK.*$", text, re.IGNORECASE | re.MULTILINE)
        source = io.StringIO(text[start.end():] if start else text)
    try:  # pyNastran's own logger, quiet: machdyn reports what is wrong
        from cpylog import SimpleLogger

        model = BDF(log=SimpleLogger(level="critical"))
    except ImportError:
        model = BDF(debug=None)
    try:
        model.read_bdf(source, punch=punch, xref=False, validate=True)
    except AssertionError as exc:
        text = str(exc)
        if "must be between [0, 6]" in text:
            _fail(str(path), f"a DMIG entry names a component that does not exist ({text}); "
                             "a GRID has components 1-6, a scalar point (SPOINT) 0 or blank")
        _fail(str(path), f"pyNastran cannot read a card: {text}")
    except Exception as exc:  # pyNastran raises many kinds; the file is what is wrong
        _fail(str(path), f"pyNastran cannot read this Nastran file: {type(exc).__name__}: "
                         f"{exc}".strip())
    return model


def dmig_names(model) -> list[str]:
    return sorted(model.dmig)


def dmig(model, name: str, source: str) -> Labelled:
    """The DMIG matrix ``name`` of a model read by :func:`read_bulk`."""
    if name not in model.dmig:
        names = ", ".join(dmig_names(model)) or "none"
        _fail(source, f"has no DMIG matrix {name!r} (DMIG matrices in the file: {names})")
    d = model.dmig[name]
    where = f"{source}: DMIG {name}"
    if d.tin not in (1, 2) or d.is_complex:
        _fail(where, f"is complex (TIN={d.tin}); a stiffness or mass matrix must be real "
                     "(TIN 1 or 2)")
    if d.matrix_form not in (1, 6):
        _fail(where, f"has IFO={d.matrix_form}; machdyn reads square (IFO=1) and symmetric "
                     "(IFO=6) matrices")
    rows = np.asarray(d.GCi, dtype=np.int64).reshape(-1, 2)
    cols = np.asarray(d.GCj, dtype=np.int64).reshape(-1, 2)
    values = np.asarray(d.Real, dtype=float).reshape(-1)
    if not len(values):
        _fail(where, "has no entries")
    for lab in (rows, cols):
        bad = np.nonzero((lab[:, 1] < 0) | (lab[:, 1] > 6))[0]
        if len(bad):
            g, c = lab[bad[0]]
            _fail(where, f"point {g} component {c} does not exist: a GRID has components 1-6, "
                         "a scalar point (SPOINT) 0")
    return Labelled(name, source, rows, cols, values, one_triangle=d.matrix_form == 6)


def _rectangular(coord, cid: int, gid: int, field: str, source: str):
    if coord is None:
        _fail(source, f"GRID {gid}: {field}={cid} names a coordinate system that is not in "
                      "the file")
    if getattr(coord, "Type", None) != "R" or not getattr(coord, "is_resolved", False):
        _fail(source, f"GRID {gid}: {field}={cid} is a {type(coord).__name__}; machdyn reads "
                      "rectangular systems given in the basic system (CORD2R with RID 0) "
                      "only: give the node coordinates in a manifest, or output the grid in "
                      "the basic system")
    beta = np.asarray(coord.beta(), float)
    return np.asarray(coord.origin, float), beta


def geometry(model, source: str) -> Geometry:
    """GRID positions (basic system), displacement systems, SPOINTs and a-set cards."""
    grids: dict = {}
    cd: dict = {}
    for gid, node in model.nodes.items():
        xyz = np.asarray(node.xyz, float)
        if node.cp:
            origin, beta = _rectangular(model.coords.get(node.cp), node.cp, gid, "CP", source)
            xyz = origin + beta.T @ xyz
        grids[int(gid)] = xyz
        if node.cd:
            cd[int(gid)] = _rectangular(model.coords.get(node.cd), node.cd, gid, "CD",
                                        source)[1]
    spoints = frozenset(int(s) for s in model.spoints)
    labels: set = set()
    found = False
    for cards, default in ((model.asets, None), (model.qsets, "0")):
        for card in cards:
            found = True
            ids = list(getattr(card, "node_ids", ()) or ())
            comps = getattr(card, "components", None)
            if isinstance(comps, (list, tuple)):  # ASET: one component string per node
                pairs = zip(ids, comps)
            else:
                pairs = ((i, comps) for i in ids)
            for pid, comp in pairs:
                text = str(comp if comp not in (None, "") else (default or "0"))
                for ch in text:
                    labels.add((int(pid), int(ch)))
    return Geometry(grids, cd, spoints, tuple(sorted(labels)) if found else None, source)


def companions(path: Path) -> list[Path]:
    """Nastran bulk files next to ``path`` with the same name (``x.op4`` -> ``x.asm``, ...)."""
    out = []
    for suffix in COMPANION_SUFFIXES:
        p = path.with_suffix(suffix)
        if p != path and p.is_file():
            out.append(p)
    return out


def aset_order(geom: Geometry, where: str) -> list[tuple[int, int]]:
    """The labels of the a-set in Nastran's order without resequencing: points by ascending
    id (grids and scalar points together), components ascending within a grid.

    From ASET/ASET1 and QSET/QSET1 cards when there are any, else every GRID with its six
    components and every SPOINT (what the .asm/.pch of an external superelement holds).
    """
    if geom.aset is not None:
        labels = set(geom.aset)
    else:
        if not geom.grids:
            _fail(where, f"{geom.source} has neither ASET/QSET cards nor GRID cards, so the "
                         "order of the matrix rows is unknown")
        labels = {(g, c) for g in geom.grids for c in range(1, 7)}
        labels |= {(s, 0) for s in geom.spoints}
    return sorted(labels)


def op4_matrices(path: str | Path) -> dict:
    """name -> (form, dense float array) of every matrix of an OP4 file (binary or text)."""
    path = Path(path)
    if not path.is_file():
        _fail(str(path), "the OP4 file does not exist")
    read_op4 = _pynastran(path, "op4").read_op4

    try:
        raw = read_op4(str(path), debug=None)
    except Exception as exc:  # pyNastran raises many kinds; the file is what is wrong
        _fail(str(path), f"pyNastran cannot read this OP4 file ({type(exc).__name__}: {exc}); "
                         "an OUTPUT4 file, binary or text, is expected")
    out = {}
    for name, mat in raw.items():
        data = mat.data
        if isinstance(data, list):  # several matrices of one name: the first
            data, form = data[0], mat.form[0]
        else:
            form = mat.form
        data = data.toarray() if hasattr(data, "toarray") else np.asarray(data)
        if np.iscomplexobj(data):
            _fail(str(path), f"matrix {name} is complex; a stiffness or mass matrix is real")
        out[str(name).strip()] = (form, np.asarray(data, dtype=float))
    return out


def choose(names, wanted: str | None, candidates: tuple, role: str, where: str) -> str:
    """The matrix name to use: ``wanted`` if given, else the first candidate present."""
    names = list(names)
    if wanted is not None:
        if wanted not in names:
            _fail(where, f"has no matrix {wanted!r} for the {role} (matrices in the file: "
                         f"{', '.join(names) or 'none'})")
        return wanted
    for c in candidates:
        if c in names:
            return c
    letter = "K" if role == "stiffness" else "M"
    example = next((n for n in names if n.upper().startswith(letter)), "NAME")
    hint = (f"; name it in a manifest, e.g. '{role}: {Path(where).name}:{example}'" if names
            else "; EXTSEOUT(ASMBULK,EXTBULK,DMIGPCH) punches KAAX and MAAX to the .pch file")
    _fail(where, f"has no {role} matrix named {' or '.join(candidates)} (matrices in the file: "
                 f"{', '.join(names) or 'none'}){hint}")
