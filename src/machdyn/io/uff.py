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

pyuff is imported inside the functions: machdyn needs it only to write or read UFF.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..analysis.frf import DIRECTIONS, FRF, Channel
from ..errors import MachdynError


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


def read_uff(path, nodes: dict[str, int] | None = None) -> FRF:
    """Read the dataset-58 FRF records of ``path`` back into an :class:`FRF`.

    Channels are rebuilt from ID line 2 when machdyn wrote it, else from node numbers
    (``nodes`` maps names to numbers; unknown numbers become ``node<k>``) and directions.
    Records must share one abscissa and form a full out x in grid.
    """
    import pyuff

    sets = [s for s in pyuff.UFF(str(path)).read_sets() if int(s.get("type", 0)) == 58]
    if not sets:
        raise MachdynError(f"{path}: no UFF 58 records")
    names = {v: k for k, v in (nodes or {}).items()}

    def channel(node, direction, text) -> Channel:
        if text:
            p, d = text.rsplit(":", 1)
            rel = None
            if "-" in p and p not in (nodes or {}):
                p, rel = p.split("-", 1)
            return Channel(p, d, rel)
        point = names.get(int(node), f"node{int(node)}")
        return Channel(point, DIRECTIONS[abs(int(direction)) - 1])

    outs: list[Channel] = []
    ins: list[Channel] = []
    pairs = {}
    x = None
    method = "uff"
    for s in sets:
        id2 = str(s.get("id2", ""))
        ro = rr = ""
        if id2.startswith("response ") and " / reference " in id2:
            ro, rr = id2[len("response "):].split(" / reference ", 1)
            ro, rr = ro.strip(), rr.strip()
        co = channel(s["rsp_node"], s["rsp_dir"], ro)
        ci = channel(s["ref_node"], s["ref_dir"], rr)
        id3 = str(s.get("id3", ""))
        if "method " in id3:
            method = id3.rsplit("method ", 1)[1].strip()
        if co not in outs:
            outs.append(co)
        if ci not in ins:
            ins.append(ci)
        pairs[(co, ci)] = np.asarray(s["data"], dtype=complex)
        xs = np.asarray(s["x"], dtype=float)
        if x is None:
            x = xs
        elif xs.shape != x.shape or not np.allclose(xs, x):
            raise MachdynError(f"{path}: UFF 58 records with different abscissae")
    h = np.empty((len(outs), len(ins), x.size), dtype=complex)
    for a, co in enumerate(outs):
        for b, ci in enumerate(ins):
            if (co, ci) not in pairs:
                raise MachdynError(f"{path}: no record for {co.name} / {ci.name}")
            h[a, b] = pairs[(co, ci)]
    return FRF(x, h, tuple(outs), tuple(ins), method)
