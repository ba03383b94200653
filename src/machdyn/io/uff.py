"""FRFs as Universal File Format dataset 58 (via pyuff), as modal-test software reads them.

One record per (output, input) pair, in the order ``for out: for in:``. Each record is a
function of type 4 (frequency response function), complex double, even abscissa in Hz
(``abscissa_min`` the first frequency, ``abscissa_inc`` the step; the frequencies must be
evenly spaced), receptance in m/N (ordinate: displacement, data type 8, length exponent 1;
denominator: excitation force, data type 13, force exponent 1).

Numbering: the model's points get node numbers 1, 2, ... in the order of
``placement.points`` (the model's order); ``nodes`` may pass another numbering. Directions
are 1 … 6 = +X, +Y, +Z, +RX, +RY, +RZ. A relative channel (``a`` relative to ``b``) is
written at ``a``'s node; ID line 2 names both channels (``response tcp-table:x / reference
tcp-table:x``) and ID line 3 the method, so the record says what it holds.

Reading (:func:`read_uff`, and :func:`read_uff58` for the tool point of ``machdyn lobes
--uff``) takes a regular file of at most :data:`MAX_UFF_BYTES` (a FIFO or a device is
refused before it is opened), turns pyuff's failures into an error that names the file, and
checks every FRF record it uses: whole-number directions and nodes, as many abscissa values
as ordinates (``num_pts`` of them where the record says), all finite, the abscissa
increasing; an error names the record (its number and line in the file).

pyuff is imported inside the functions: machdyn needs it only to write or read UFF.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..analysis.chatter import FRFDynamics
from ..analysis.frf import DIRECTIONS, FRF, Channel
from ..errors import MachdynError

#: largest UFF file read (bytes): four FRF records of 100,000 lines take about 10 MB; pyuff
#: parses about 5 MB a second and holds the file and its numbers in memory
MAX_UFF_BYTES = 50_000_000


def node_numbers(points) -> dict[str, int]:
    """Node numbers 1, 2, ... of the point names in their given order."""
    return {name: i + 1 for i, name in enumerate(points)}


def _even(f: np.ndarray) -> tuple[float, float]:
    if f.size < 2:
        return float(f[0]) if f.size else 0.0, 0.0
    step = np.diff(f)
    if not np.allclose(step, step[0], rtol=1e-9, atol=0.0):
        raise MachdynError("UFF 58 needs evenly spaced frequencies")
    return float(f[0]), float(step[0])


def records(result: FRF, nodes: dict[str, int]) -> list[dict]:
    """The pyuff dataset-58 dictionaries of an FRF (see the module docstring)."""
    from pyuff.datasets.dataset_58 import prepare_58

    f0, df = _even(np.asarray(result.frequency_hz, float))
    out = []
    for o, co in enumerate(result.outputs):
        for i, ci in enumerate(result.inputs):
            for c in (co, ci):
                if c.point not in nodes:
                    raise MachdynError(f"no node number for point {c.point!r}")
            out.append(prepare_58(
                binary=0,
                id1=f"machdyn FRF {co.name} / {ci.name}"[:80],
                id2=f"response {co.name} / reference {ci.name}"[:80],
                id3=f"receptance m/N, method {result.method}"[:80],
                id4="machdyn",
                id5="NONE",
                func_type=4, ver_num=0, load_case_id=0,
                rsp_ent_name=co.point[:10], rsp_node=nodes[co.point], rsp_dir=co.index + 1,
                ref_ent_name=ci.point[:10], ref_node=nodes[ci.point], ref_dir=ci.index + 1,
                ord_data_type=6, num_pts=result.frequency_hz.size, abscissa_spacing=1,
                abscissa_min=f0, abscissa_inc=df, z_axis_value=0.0,
                abscissa_spec_data_type=18, abscissa_len_unit_exp=0,
                abscissa_force_unit_exp=0, abscissa_temp_unit_exp=0,
                abscissa_axis_units_lab="Hz",
                ordinate_spec_data_type=8, ordinate_len_unit_exp=1,
                ordinate_force_unit_exp=0, ordinate_temp_unit_exp=0,
                ordinate_axis_units_lab="m",
                orddenom_spec_data_type=13, orddenom_len_unit_exp=0,
                orddenom_force_unit_exp=1, orddenom_temp_unit_exp=0,
                orddenom_axis_units_lab="N",
                z_axis_spec_data_type=0, z_axis_len_unit_exp=0, z_axis_force_unit_exp=0,
                z_axis_temp_unit_exp=0, z_axis_axis_units_lab="NONE",
                data=np.asarray(result.H[o, i], dtype=complex),
                x=np.asarray(result.frequency_hz, dtype=float),
                spec_data_type=26))
    return out


def write_uff(path, result: FRF, points=None, nodes: dict[str, int] | None = None) -> Path:
    """Write ``result`` to ``path`` (a ``.uff`` file, replaced) as dataset-58 records.

    ``points`` are the model's point names in order (node numbers 1, 2, ...), or ``nodes``
    the numbering itself; by default the points of the channels in order of appearance.
    """
    import pyuff

    if nodes is None:
        if points is None:
            points = list(dict.fromkeys(c.point for c in result.outputs + result.inputs))
        nodes = node_numbers(points)
    path = Path(path)
    if path.exists():
        path.unlink()
    pyuff.UFF(str(path)).write_sets(records(result, nodes), mode="overwrite")
    return path


class _Where:
    """``file:line: record k`` of a UFF file, for messages."""

    def __init__(self, path, option: str | None, lines: list[int]):
        self.head = f"{option} {path}" if option else str(path)
        self.lines = lines

    def __call__(self, k: int | None = None) -> str:
        if k is None:
            return self.head
        line = self.lines[k] if k < len(self.lines) else None
        return f"{self.head}{f':{line}' if line else ''}: record {k + 1}"


def _read_sets(path, option: str | None) -> tuple[list, _Where]:
    """The datasets of a UFF file (a list, one dict per record, also for one record), and
    where each record starts."""
    from .inputs import check_file, read_bytes

    what = option or "UFF file"
    check_file(path, what, MAX_UFF_BYTES)
    import pyuff

    try:
        with np.errstate(all="ignore"):  # a damaged number becomes inf or NaN: refused below
            uff = pyuff.UFF(str(path))
            sets = uff.read_sets() if uff.get_n_sets() else []
    except Exception as exc:  # pyuff raises bare Exceptions (and others) on malformed files
        head = f"{option} {path}" if option else str(path)
        raise MachdynError(f"{head}: not a readable UFF file ({exc})") from None
    if isinstance(sets, dict):  # pyuff returns one record as the dict itself
        sets = [sets]
    lines: list[int] = []
    # where pyuff found each record (byte offsets; not public, so only where it is there)
    starts = np.asarray(getattr(uff, "_block_ind", []))
    if sets and starts.ndim == 2 and starts.shape[0] == len(sets):
        raw = read_bytes(path, what, MAX_UFF_BYTES)
        lines = [raw.count(b"\n", 0, int(a)) + 1 for a in starts[:, 0]]
    return list(sets), _Where(path, option, lines)


def _whole(s: dict, key: str, where: str, default=None) -> int:
    v = s.get(key, default)
    try:
        f = float(v)
    except (TypeError, ValueError):
        f = math.nan
    if not (math.isfinite(f) and f == int(f)):
        raise MachdynError(f"{where}: {key} {v!r} is not a whole number")
    return int(f)


def _frf_record(s: dict, where: str) -> tuple[np.ndarray, np.ndarray]:
    """The abscissa and ordinate of a dataset-58 record, checked: 1-D, one value per
    abscissa value (``num_pts`` where given), finite, the abscissa increasing."""
    try:
        x = np.asarray(s.get("x"), float)
        h = np.asarray(s.get("data"), complex)
    except (TypeError, ValueError):
        raise MachdynError(f"{where}: the record's values are not numbers") from None
    if x.ndim != 1 or h.ndim != 1 or x.size == 0:
        raise MachdynError(f"{where}: the record holds no FRF values")
    if x.size != h.size:
        raise MachdynError(f"{where}: {x.size} abscissa values but {h.size} ordinates; "
                           "each line needs its value (a truncated or damaged record)")
    n = s.get("num_pts")
    if n is not None and _whole(s, "num_pts", where) != h.size:
        raise MachdynError(f"{where}: the record says {int(n)} points (num_pts) but holds "
                           f"{h.size}; a truncated or damaged record")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(h))):
        raise MachdynError(f"{where}: the record holds values that are not finite")
    if np.any(np.diff(x) <= 0):
        raise MachdynError(f"{where}: the abscissa (Hz) must increase")
    return x, h


def _is58(s) -> bool:
    try:
        return isinstance(s, dict) and int(s.get("type", 0)) == 58
    except (TypeError, ValueError):
        return False


def read_uff(path, nodes: dict[str, int] | None = None) -> FRF:
    """Read the dataset-58 FRF records of ``path`` back into an :class:`FRF`.

    Channels are rebuilt from ID line 2 when machdyn wrote it, else from node numbers
    (``nodes`` maps names to numbers; unknown numbers become ``node<k>``) and directions.
    Records must share one abscissa and form a full out x in grid; a file of one record
    (``frf --dir x --out``) is one channel.
    """
    sets, where = _read_sets(path, None)
    recs = [(k, s) for k, s in enumerate(sets) if _is58(s)]
    if not recs:
        raise MachdynError(f"{path}: no UFF 58 records")
    names = {v: k for k, v in (nodes or {}).items()}

    def channel(node, direction, text, at) -> Channel:
        if text:
            p, sep, d = text.rpartition(":")
            if not sep or d not in DIRECTIONS or not p:
                raise MachdynError(f"{at}: ID line 2 channel {text!r} is not POINT:DIRECTION")
            rel = None
            if "-" in p and p not in (nodes or {}):
                p, rel = p.split("-", 1)
            return Channel(p, d, rel)
        if not 1 <= abs(direction) <= len(DIRECTIONS):
            raise MachdynError(f"{at}: direction {direction} is not one of +-1 ... "
                               f"{len(DIRECTIONS)}")
        point = names.get(node, f"node{node}")
        return Channel(point, DIRECTIONS[abs(direction) - 1])

    outs: list[Channel] = []
    ins: list[Channel] = []
    pairs = {}
    x = None
    method = "uff"
    for k, s in recs:
        at = where(k)
        id2 = str(s.get("id2", ""))
        ro = rr = ""
        if id2.startswith("response ") and " / reference " in id2:
            ro, rr = id2[len("response "):].split(" / reference ", 1)
            ro, rr = ro.strip(), rr.strip()
        co = channel(_whole(s, "rsp_node", at), _whole(s, "rsp_dir", at), ro, at)
        ci = channel(_whole(s, "ref_node", at), _whole(s, "ref_dir", at), rr, at)
        id3 = str(s.get("id3", ""))
        if "method " in id3:
            method = id3.rsplit("method ", 1)[1].strip()
        xs, h = _frf_record(s, at)
        if (co, ci) in pairs:
            raise MachdynError(f"{at}: a second record for {co.name} / {ci.name}")
        if co not in outs:
            outs.append(co)
        if ci not in ins:
            ins.append(ci)
        pairs[(co, ci)] = h
        if x is None:
            x = xs
        elif xs.shape != x.shape or not np.allclose(xs, x):
            raise MachdynError(f"{at}: UFF 58 records with different abscissae")
    h = np.empty((len(outs), len(ins), x.size), dtype=complex)
    for a, co in enumerate(outs):
        for b, ci in enumerate(ins):
            if (co, ci) not in pairs:
                raise MachdynError(f"{path}: no record for {co.name} / {ci.name}")
            h[a, b] = pairs[(co, ci)]
    return FRF(x, h, tuple(outs), tuple(ins), method)


#: UFF 58 ordinate data types (numerator): displacement, velocity, acceleration
_UFF_ORDINATE = {8: 0, 11: 1, 12: 2}
_UFF_AXES = ("x", "y", "z")


def read_uff58(path, option: str | None = None) -> FRFDynamics:
    """The tool-point receptance (xx, xy, yx, yy) from the FRF records of a UFF 58 file.

    Records of function type 4 (FRF) whose response and reference directions are +-X or
    +-Y (directions 1, 2; a negative direction flips the sign) are taken; they must share
    one abscissa (Hz) and give each of the four pairs once (one response and one reference
    node each, as for a tool point). Ordinates of displacement (receptance, m/N), velocity
    (mobility) or acceleration (accelerance) over force are turned into receptance
    (``H = Y / (i w) = A / (-w^2)``), SI units assumed (m, N). Records of other directions
    (z, rotations) are ignored; a file without the four is an error that says what it
    holds. ``option`` (e.g. ``"--uff"``) heads the messages."""
    sets, where = _read_sets(path, option)
    recs = [(k, s) for k, s in enumerate(sets) if _is58(s)]
    if not recs:
        raise MachdynError(f"{where()}: no UFF 58 (function) records")
    found: dict[tuple[int, int], tuple] = {}
    seen = []
    for k, s in recs:
        at = where(k)
        if _whole(s, "func_type", at, 4) != 4:
            continue
        ro, rr = _whole(s, "rsp_dir", at), _whole(s, "ref_dir", at)
        seen.append(f"{_dir_name(ro)}/{_dir_name(rr)}")
        if abs(ro) not in (1, 2) or abs(rr) not in (1, 2):
            continue
        nodes = (_whole(s, "rsp_node", at), _whole(s, "ref_node", at))
        key = (abs(ro) - 1, abs(rr) - 1)
        if key in found:
            raise MachdynError(
                f"{at}: a second record for the pair {_UFF_AXES[key[0]]}{_UFF_AXES[key[1]]} "
                f"(response/reference nodes {found[key][2]} and {nodes}); give one tool "
                "point")
        kind = _whole(s, "ordinate_spec_data_type", at, 8)
        if kind not in _UFF_ORDINATE:
            raise MachdynError(f"{at}: record {_dir_name(ro)}/{_dir_name(rr)} has ordinate "
                               f"data type {kind}; lobes need displacement (8), velocity (11) "
                               "or acceleration (12) over force")
        x, h = _frf_record(s, at)
        h = h * np.sign(ro) * np.sign(rr)
        power = _UFF_ORDINATE[kind]
        if power:
            with np.errstate(divide="ignore", invalid="ignore"):  # 0 Hz is left out below
                h = h / (1j * 2 * np.pi * x) ** power
        found[key] = (x, h, nodes)
    missing = [f"{_UFF_AXES[a]}{_UFF_AXES[b]}" for a in range(2) for b in range(2)
               if (a, b) not in found]
    if missing:
        raise MachdynError(
            f"{where()}: no FRF record for {', '.join(missing)} (response/reference "
            f"directions +-X, +-Y); the file holds {', '.join(seen) or 'no FRF records'}. "
            "Lobes need the four receptances xx, xy, yx, yy of the tool point")
    x0 = found[(0, 0)][0]
    for (a, b), (x, _, _) in found.items():
        if x.shape != x0.shape or not np.allclose(x, x0, rtol=1e-9, atol=1e-12):
            raise MachdynError(f"{where()}: the records do not share one abscissa "
                               f"({_UFF_AXES[a]}{_UFF_AXES[b]} differs from xx)")
    keep = x0 > 0
    if np.count_nonzero(keep) < 3:
        raise MachdynError(f"{where()}: the FRF has {np.count_nonzero(keep)} lines above "
                           "0 Hz; lobes need at least 3")
    h = np.array([[found[(a, b)][1][keep] for b in range(2)] for a in range(2)])
    if not np.all(np.isfinite(h)):
        raise MachdynError(f"{where()}: the FRF holds values that are not finite")
    try:
        return FRFDynamics(x0[keep], h)
    except MachdynError as exc:
        raise MachdynError(f"{where()}: {exc}") from None


def _dir_name(d: int) -> str:
    names = ("x", "y", "z", "rx", "ry", "rz")
    return ("-" if d < 0 else "") + (names[abs(d) - 1] if 1 <= abs(d) <= 6 else str(d))
