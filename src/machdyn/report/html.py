"""One self-contained HTML page of a model: summary, warnings, plots and animated 3D modes.

``report_html(model, pose, sweep)`` gives the page as text and ``write_report(path, ...)``
writes it. The page needs no network: three.js (vendored from the npm registry, MIT licence,
``vendor/``), the page's own script and its styles are inline, and the data are one JSON
block. Compute first, draw second: :func:`report_inputs` runs the analyses (operating point,
modes and energy shares at each pose of the 3D view, plausibility checks) and returns plain
data; :func:`render` only lays out and draws them.

What the 3D view draws (all in the machine frame, each body placed by its frame at the pose):

* a beam as a box of its section along its axis: the solid rectangle with the section's radii
  of gyration, ``sqrt(12 Iy / A)`` along the local z and ``sqrt(12 Iz / A)`` along y (exact
  for a solid rectangle; a thin-walled box draws about 40 % larger than its outline);
  each cross-section moves with its node's translation and rotation from the mode shape;
* a rigid body as its own surface mesh where the model file names one (``surface:``, an OBJ
  or STL file), else as the uniform box of its mass and inertia (principal axes; a point
  mass as a small cube), moving with its six DOF (translation and small rotation);
* a modal body as its surface mesh when known, else its interface nodes as points; a surface
  vertex moves by inverse-distance (Shepard, power 2) interpolation of the rigid motions of
  its four nearest interface nodes (the body's fixed-interface modes are not drawn: the
  reduced body does not keep their shapes);
* carriages and ball-screw nuts as small boxes, rails and screw shafts as lines, points (the
  tool) as dots, each moving with the body it belongs to.

Each mode is scaled to a largest nodal translation of 1 and drawn with
``amplitude * size * sin(phase)``, ``size`` the diagonal of the machine's bounding box.
A transient's playback draws, at each of its frames, the bodies at the commanded pose and
their elastic motion since t = 0 (``reduced.basis @ modal``), scaled together to a largest
translation of ``amplitude * size``.
"""

from __future__ import annotations

import base64
import html
import json
import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

from ..analysis.energy import EnergyShares, energy_shares
from ..analysis.modal import ModalResult, modal
from ..analysis.operating import Stiffness, system_at
from ..bodies import BeamPart, ModalPart, RigidPart
from ..kinematics import body_frames, rotate_dofs
from ..model.core import GROUND, BallScrewJoint, LinearGuide, Model
from ..placement import Placement, check_pose, dof_rotations, place
from ..preparation import prepare
from ..structure import Structure
from ..summary import model_summary
from ..units import pose_text

__all__ = ["ReportInputs", "PoseModes", "report_inputs", "render", "report_html",
           "write_report", "THREE_VERSION", "PAGE_LIMIT_BYTES"]

#: three.js release bundled in ``vendor/three.bundle.min.js``.
THREE_VERSION = "0.187.0"
#: The page stays below this size for the shipped examples (tested), so it can be mailed.
PAGE_LIMIT_BYTES = 2_000_000
#: Interface nodes that move a vertex of a modal body's surface.
IDW_NEIGHBOURS = 4
#: Poses of a sweep drawn in the 3D view when no pose is given: first, middle and last.
SWEEP_VIEW_POSES = 3
#: Channel pairs of an FRF drawn (its direct pairs first).
MAX_FRF_PAIRS = 9
#: Samples of a transient's tracking-error plot, and frames of its playback in the 3D view.
TRANSIENT_PLOT_SAMPLES = 2000
PLAYBACK_FRAMES = 150


@dataclass(frozen=True)
class PoseModes:
    """Modes at one pose of the 3D view: the placement, the modes and their energy shares."""

    pose: dict[str, float]
    placement: Placement
    modes: ModalResult
    shares: EnergyShares


@dataclass(frozen=True)
class ReportInputs:
    """Everything the page shows, computed: model, prepared structure, summary, the modes at
    each pose of the 3D view, an optional sweep and every warning (text)."""

    model: Model
    structure: Structure
    summary: dict
    views: tuple[PoseModes, ...]
    sweep: object = None
    warnings: tuple[str, ...] = ()
    notes: tuple[str, ...] = ()
    title: str = ""
    stiffness: Stiffness = Stiffness.LOAD
    frf: object = None
    transient: object = None


def _view_poses(model: Model, pose, sweep) -> list[dict[str, float]]:
    if pose is not None:
        poses = pose if isinstance(pose, (list, tuple)) else [pose]
        return [check_pose(model, p) for p in poses]
    if sweep is not None and len(sweep.poses):
        n = len(sweep.poses)
        picks = sorted({round(k * (n - 1) / max(SWEEP_VIEW_POSES - 1, 1))
                        for k in range(SWEEP_VIEW_POSES)}) if n > 1 else [0]
        return [check_pose(model, sweep.pose(p)) for p in picks]
    return [check_pose(model, None)]


def report_inputs(model: Model, pose=None, sweep=None, n_modes: int = 8, *,
                  stiffness: Stiffness = Stiffness.LOAD, gravity=None, loads=None,
                  notes=(), title: str | None = None, frf=None,
                  transient=None) -> ReportInputs:
    """Run what the page shows: at each pose of the 3D view (``pose``: one pose, a list of
    poses, or None for the sweep's first, middle and last pose, else the home pose) the
    operating point with ``stiffness`` under ``gravity`` and ``loads``, the first ``n_modes``
    modes and their energy shares; the model's plausibility warnings. ``notes`` are extra
    warnings to show (the loader's, say). ``frf`` (an :class:`~machdyn.analysis.frf.FRF`)
    and ``transient`` (a :class:`~machdyn.analysis.transient.Transient`) are shown as
    computed."""
    from ..model.plausibility import check, format_warning

    structure = prepare(model)
    views = []
    warn: list[str] = [format_warning(model, w) for w in check(model)]
    for p in _view_poses(model, pose, sweep):
        placement = place(structure, p)
        system = system_at(structure, placement, stiffness, gravity, loads)
        modes = modal(system, n=n_modes)
        views.append(PoseModes(placement.pose, placement, modes, energy_shares(system, modes)))
        where = pose_text(model, placement.pose)
        warn += [f"at {where}: {w}" for w in modes.warnings]
        warn += [f"at {where}: free motion: {m}" for m in modes.mechanisms]
    if sweep is not None:
        warn += [f"sweep: {w}" for w in sweep.warnings]
    if frf is not None:
        warn += [f"FRF: {w}" for w in frf.notes]
    warn += [str(n) for n in notes]
    seen: dict[str, None] = dict.fromkeys(warn)
    return ReportInputs(model, structure, model_summary(model, structure), tuple(views),
                        sweep, tuple(seen), tuple(notes), title or model.name, stiffness,
                        frf, transient)


# ------------------------------------------------------------------------------ encoding

def _b64(a, dtype) -> str:
    return base64.b64encode(np.ascontiguousarray(a, dtype=dtype).tobytes()).decode("ascii")


def _f32(a) -> str:
    return _b64(np.asarray(a, float).ravel(), "<f4")


def _i32(a) -> str:
    return _b64(np.asarray(a).ravel(), "<i4")


def _finite(x):
    """JSON-safe number (NaN and inf become None)."""
    x = float(x)
    return x if math.isfinite(x) else None


# ------------------------------------------------------------------------------ geometry

@dataclass
class _Anchors:
    """Nodes whose rigid motion ``[u; theta]`` (machine frame) moves drawn vertices."""

    position: list = field(default_factory=list)  # home position, body axes
    body: list = field(default_factory=list)
    dofs: list = field(default_factory=list)  # (6,) DOF indices, -1 where none

    def add(self, body: int, x, dofs) -> int:
        d = np.full(6, -1, dtype=int)
        d[: len(dofs)] = dofs
        self.position.append(np.asarray(x, float))
        self.body.append(body)
        self.dofs.append(d)
        return len(self.position) - 1


def _part_anchors(anchors: _Anchors, part, body: int) -> list[int]:
    if isinstance(part, RigidPart):
        return [anchors.add(body, part.centre, part.dofs)]
    if isinstance(part, BeamPart):
        nd = part.node_dofs.reshape(-1, 6)
        return [anchors.add(body, x, d) for x, d in zip(part.nodes, nd)]
    if isinstance(part, ModalPart):
        k = part.reduced.dofs_per_node
        return [anchors.add(body, x, part.start + k * i + np.arange(k))
                for i, x in enumerate(part.nodes)]
    return []  # pragma: no cover - every part kind is listed above


def _box(centre, axes, half) -> tuple[np.ndarray, np.ndarray]:
    """24 vertices (4 per face) and 12 triangles of a box: ``axes`` rows are its unit edge
    directions, ``half`` its half sizes."""
    c = np.asarray(centre, float)
    ax = np.asarray(axes, float) * np.asarray(half, float)[:, None]
    verts, tris = [], []
    for k in range(3):
        i, j = (k + 1) % 3, (k + 2) % 3
        for s in (1.0, -1.0):
            base = len(verts)
            f = c + s * ax[k]
            quad = [f - ax[i] - ax[j], f + ax[i] - ax[j], f + ax[i] + ax[j], f - ax[i] + ax[j]]
            verts += quad if s > 0 else quad[::-1]
            tris += [(base, base + 1, base + 2), (base, base + 2, base + 3)]
    return np.array(verts), np.array(tris)


def _beam_mesh(part: BeamPart) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Vertices, triangles and the node of each vertex of a beam's box of section: four side
    strips (each with its own vertices, for sharp edges) and two end caps."""
    sec = part.section
    hy = 0.5 * math.sqrt(12.0 * sec.Iz / sec.A)
    hz = 0.5 * math.sqrt(12.0 * sec.Iy / sec.A)
    e2, e3 = part.frame[1] * hy, part.frame[2] * hz
    corners = [-e2 - e3, e2 - e3, e2 + e3, -e2 + e3]
    n = len(part.nodes)
    verts, tris, node = [], [], []
    for s in range(4):
        a, b = corners[s], corners[(s + 1) % 4]
        base = len(verts)
        for i, x in enumerate(part.nodes):
            verts += [x + a, x + b]
            node += [i, i]
        for i in range(n - 1):
            p = base + 2 * i
            tris += [(p, p + 2, p + 1), (p + 1, p + 2, p + 3)]
    for i, flip in ((0, True), (n - 1, False)):
        base = len(verts)
        verts += [part.nodes[i] + c for c in corners]
        node += [i] * 4
        t = [(base, base + 1, base + 2), (base, base + 2, base + 3)]
        tris += [tuple(reversed(x)) for x in t] if flip else t
    return np.array(verts), np.array(tris), np.array(node)


def _principal_box(part: RigidPart, floor: float) -> tuple[np.ndarray, np.ndarray]:
    """Principal axes (rows) and half sizes (m) of the uniform box of a rigid body's mass and
    inertia; at least ``floor`` (a point mass is a cube of that half size)."""
    inertia = np.asarray(part.inertia, float)
    if inertia.ndim == 1:
        inertia = np.diag(inertia)
    w, v = np.linalg.eigh(inertia)
    if part.mass <= 0 or not np.any(w > 0):
        return np.eye(3), np.full(3, floor)
    s = w.sum()
    size2 = 6.0 * (s - 2.0 * w) / part.mass  # a^2 = 6 (Iyy + Izz - Ixx) / m
    half = 0.5 * np.sqrt(np.clip(size2, 0.0, None))
    return v.T, np.maximum(half, floor)


def _screw_span(j: BallScrewJoint) -> float | None:
    law = j.law
    for obj in (law, getattr(law, "screw", None), getattr(law, "shaft", None)):
        span = getattr(obj, "span", None)
        if isinstance(span, (int, float)) and span > 0:
            return float(span)
    return None


def _scene(inputs: ReportInputs) -> dict:
    """Meshes (home positions in their body's axes), anchors, and per pose the body frames
    and every mode's normalised anchor motion and strain-energy shares."""
    model, st = inputs.model, inputs.structure
    names = [GROUND] + list(st.parts)
    index = {n: i for i, n in enumerate(names)}
    anchors = _Anchors()
    body_anchors = {n: _part_anchors(anchors, p, index[n]) for n, p in st.parts.items()}
    apos = np.array(anchors.position).reshape(-1, 3)

    first = inputs.views[0].placement.frames
    world = [first[n].apply(x) for n, p in st.parts.items() for x in p.nodes]
    bodies = {b.name: b for b in model.bodies}

    def surface_of(n, p):
        """The drawn surface of a part: a modal body's reduced surface or a rigid body's
        ``surface:`` file, else None."""
        if isinstance(p, ModalPart):
            return p.reduced.surface
        if isinstance(p, RigidPart):
            return getattr(bodies.get(n), "surface", None)
        return None

    for n, p in st.parts.items():
        surf = surface_of(n, p)
        if surf is not None:
            pts = np.asarray(surf[0], float)
            world += list(pts @ first[n].R.T + first[n].t)
    for j in model.joints:
        if isinstance(j, LinearGuide):
            world += [first[j.carriage_body].apply(c.at) for c in j.carriages]
        elif isinstance(j, BallScrewJoint):
            world += [first[j.screw_body].apply(j.bearing), first[j.nut_body].apply(j.nut)]
    world += [first[p.body].apply(p.at) for p in model.points]
    world = np.array(world).reshape(-1, 3)
    lo, hi = world.min(axis=0), world.max(axis=0)
    size = float(np.linalg.norm(hi - lo)) or 1.0
    marker = 0.012 * size

    def nearest(body: str, x) -> int:
        ids = body_anchors.get(body)
        if not ids:
            return -1
        d = np.linalg.norm(apos[ids] - np.asarray(x, float), axis=1)
        return ids[int(np.argmin(d))]

    meshes: list[dict] = []

    def mesh(name, body, kind, verts, tris=None, bind=None, idw=None, colour_key=None,
             draw="mesh"):
        item = {"name": name, "body": index[body], "kind": kind, "draw": draw,
                "colour": colour_key or body,
                "positions": _f32(verts), "count": int(len(verts))}
        if tris is not None:
            tris = np.asarray(tris)
            wide = len(verts) > 65535  # 16-bit indices where they suffice
            item["index"] = _b64(tris.ravel(), "<u4" if wide else "<u2")
            item["index_bits"] = 32 if wide else 16
        if idw is not None:
            item["idw"] = [int(i) for i in idw]
        else:
            item["anchor"] = _i32(bind if bind is not None else
                                  [nearest(body, v) for v in verts])
        meshes.append(item)

    for n, p in st.parts.items():
        ids = body_anchors[n]
        if isinstance(p, BeamPart):
            v, t, node = _beam_mesh(p)
            mesh(n, n, "beam", v, t, bind=np.asarray(ids)[node])
        elif isinstance(p, RigidPart):
            surf = surface_of(n, p)
            if surf is not None:  # its own surface, moving rigidly with its six DOF
                v, t = np.asarray(surf[0], float), np.asarray(surf[1], int)
            else:
                axes, half = _principal_box(p, 0.5 * marker)
                v, t = _box(p.centre, axes, half)
            mesh(n, n, "rigid", v, t, bind=[ids[0]] * len(v))
            meshes[-1]["surface"] = surf is not None
        elif isinstance(p, ModalPart):
            surf = p.reduced.surface
            if surf is not None:
                mesh(n, n, "modal", np.asarray(surf[0], float), np.asarray(surf[1], int),
                     idw=ids)
            mesh(f"{n} interface nodes", n, "nodes", p.nodes, bind=ids, draw="points")

    for j in model.joints:
        if isinstance(j, LinearGuide):
            _guide_meshes(inputs, j, mesh, marker)
        elif isinstance(j, BallScrewJoint):
            _screw_meshes(inputs, j, mesh, marker)
    for pt in model.points:
        mesh(pt.name, pt.body, "point", np.asarray([pt.at], float), draw="points",
             colour_key=pt.name)

    poses = []
    for view in inputs.views:
        fr = view.placement.frames
        frames = [[1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0]] + [
            [*map(float, fr[n].R.ravel()), *map(float, fr[n].t)] for n in st.parts]
        phi = view.placement.to_machine(np.asarray(view.modes.shapes, float))
        dofs = np.array(anchors.dofs).reshape(-1, 6)
        modes = []
        for k in range(phi.shape[1]):
            col = np.concatenate([phi[:, k], [0.0]])  # index -1: no DOF
            motion = col[dofs]
            peak = float(np.max(np.linalg.norm(motion[:, :3], axis=1), initial=0.0))
            motion = motion / peak if peak > 0 else motion
            sh = view.shares
            strain = {} if view.modes.rigid[k] else {
                name: _finite(v) for name, v in sh.strain(k).items()}
            modes.append({
                "index": k + 1, "frequency_hz": float(view.modes.frequency_hz[k]),
                "label": view.modes.labels[k] if view.modes.labels else "",
                "rigid": bool(view.modes.rigid[k]), "strain": strain,
                "motion": _f32(motion)})
        poses.append({"text": pose_text(model, view.pose), "frames": frames, "modes": modes})
    return {"size": size, "centre": [float(x) for x in 0.5 * (lo + hi)],
            "bodies": names, "anchors": _f32(apos), "anchor_body": anchors.body,
            "meshes": meshes, "poses": poses,
            "_anchor_dofs": np.array(anchors.dofs, dtype=int).reshape(-1, 6)}


def _guide_meshes(inputs: ReportInputs, j: LinearGuide, mesh, marker: float) -> None:
    """Carriages as small boxes on the carriage body; each rail as a line on the rail body
    through its node set, or along the guide over the carriages' reach at every pose of the
    view and at both ends of each axis's travel."""
    model = inputs.model
    e = np.asarray(j.direction, float)
    e = e / np.linalg.norm(e)
    frame_axes = np.eye(3)
    for c in j.carriages:
        v, t = _box(c.at, frame_axes, np.full(3, marker))
        mesh(c.name, j.carriage_body, "carriage", v, t, colour_key=c.name)
    part = inputs.structure.parts.get(j.rail_body)
    if j.rail_nodes and isinstance(part, ModalPart):
        idx = np.asarray(part.reduced.node_sets[j.rail_nodes], int)
        pts = part.nodes[idx]
        segs = np.repeat(pts, 2, axis=0)[1:-1]
        mesh(f"{j.name} rail", j.rail_body, "rail", segs, draw="lines", colour_key="rail")
        return
    poses = [v.pose for v in inputs.views]
    for view in inputs.views:
        for a in model.axes:
            for end in (a.min, a.max):
                poses.append(dict(view.pose) | {a.name: end})
    reach = []
    for p in poses:
        fr = body_frames(model, p)
        reach.append([fr[j.rail_body].home(fr[j.carriage_body].apply(c.at))
                      for c in j.carriages])
    reach = np.array(reach)  # (pose, carriage, 3) in the rail body's home axes
    s = reach @ e
    lateral = reach[0] - np.outer(reach[0] @ e, e)
    groups: dict[tuple, list[int]] = {}
    for k, off in enumerate(lateral):
        groups.setdefault(tuple(np.round(off, 3)), []).append(k)
    segs = []
    for ks in groups.values():
        base = lateral[ks[0]]
        lo, hi = s[:, ks].min(), s[:, ks].max()
        pad = 0.5 * marker
        segs += [base + (lo - pad) * e, base + (hi + pad) * e]
    mesh(f"{j.name} rails", j.rail_body, "rail", np.array(segs), draw="lines",
         colour_key="rail")


def _screw_meshes(inputs: ReportInputs, j: BallScrewJoint, mesh, marker: float) -> None:
    """The shaft as a line on the screw body from its bearing over its span (towards the nut),
    the nut as a small box on the nut body."""
    fr = inputs.views[0].placement.frames
    e = np.asarray(j.direction, float)
    e = e / np.linalg.norm(e)
    bearing = np.asarray(j.bearing, float)
    nut_home = fr[j.screw_body].home(fr[j.nut_body].apply(j.nut))
    along = float((nut_home - bearing) @ e)
    sense = 1.0 if along >= 0 else -1.0
    span = _screw_span(j) or 1.2 * abs(along)
    mesh(f"{j.name} shaft", j.screw_body, "screw",
         np.array([bearing, bearing + sense * span * e]), draw="lines", colour_key=j.name)
    v, t = _box(j.nut, np.eye(3), np.full(3, 0.8 * marker))
    mesh(f"{j.name} nut", j.nut_body, "nut", v, t, colour_key=j.name)


# ------------------------------------------------------------------------------ plots

def _sweep_axes(sweep) -> tuple[int | None, list[int], list[int]]:
    """The sweep's abscissa (the first swept axis that takes more than one value, as the
    PNG figures have it; None without axes), the other axes that vary, and the swept axes
    that hold one value (a ``--pose`` given with ``--axis``), as column indices."""
    from ._figures import layout

    lay = layout(sweep)
    varying = [k for k, lv in enumerate(lay.levels) if lv.size > 1]
    x = lay.x
    return x, [k for k in varying if k != x], [k for k in range(len(lay.levels))
                                              if k not in varying and k != x]


def _sweep_data(model: Model, sweep) -> dict | None:
    """Series of the sweep's plots over the first axis that varies, one slice per
    combination of the other varying axes (display units: m, deg for rotary axes)."""
    if sweep is None:
        return None
    rotary = {a.name: a.rotary for a in model.axes}
    coords = np.array(sweep.poses, float).reshape(len(sweep.poses), len(sweep.axes))
    shown = coords.copy()
    for k, a in enumerate(sweep.axes):
        if rotary.get(a):
            shown[:, k] = np.degrees(shown[:, k])
    axis_label = [f"{a} ({'deg' if rotary.get(a) else 'm'})" for a in sweep.axes]
    x, others, _ = _sweep_axes(sweep)
    xs = shown[:, x] if x is not None else np.arange(1.0, len(coords) + 1.0)
    slices: dict[tuple, list[int]] = {}
    for p in range(len(coords)):
        slices.setdefault(tuple(np.round(shown[p, others], 9)), []).append(p)
    slice_list = []
    for key, idx in slices.items():
        idx = sorted(idx, key=lambda p: xs[p])
        text = ", ".join(f"{sweep.axes[k]} = {v:g} {'deg' if rotary.get(sweep.axes[k]) else 'm'}"
                         for k, v in zip(others, key)) or "all poses"
        slice_list.append({"label": text, "poses": idx})

    def col(a):
        return [_finite(x) for x in a]

    def curve_name(c: int) -> str:
        lab = sweep.labels[0][c] if sweep.labels and sweep.labels[0] else ""
        return f"mode {c + 1}" + (f": {lab}" if lab else "")

    charts = []
    series = []
    for c in range(sweep.n_modes):
        series.append({"name": curve_name(c), "y": col(sweep.frequency_hz[:, c]),
                       "group": c})
        if sweep.frequency_ideal_hz is not None:
            series.append({"name": f"mode {c + 1}, ideal joints",
                           "y": col(sweep.frequency_ideal_hz[:, c]), "group": c,
                           "dash": True})
    charts.append({"id": "frequencies", "title": "tracked natural frequencies"
                   + (" (dashed: constant ideal joint stiffness)"
                      if sweep.frequency_ideal_hz is not None else ""),
                   "ylabel": "frequency (Hz)", "series": series})
    kinds = list(sweep.joint_kinds)
    car = [k for k, kind in enumerate(kinds) if kind == "carriage"]
    scr = [k for k, kind in enumerate(kinds) if kind == "screw"]
    if car:
        charts.append({"id": "carriage_loads", "title": "normal load of each carriage "
                       "(compression positive)", "ylabel": "normal load (kN)",
                       "series": [{"name": f"{sweep.joint_names[k]} ({sweep.joint_groups[k]})",
                                   "y": col(sweep.load_N[:, k] / 1e3), "group": i}
                                  for i, k in enumerate(car)]})
        ser = []
        for i, k in enumerate(car):
            ser.append({"name": f"{sweep.joint_names[k]} normal",
                        "y": col(sweep.stiffness_N_per_m[:, k] / 1e6), "group": i})
            ser.append({"name": f"{sweep.joint_names[k]} lateral",
                        "y": col(sweep.lateral_stiffness_N_per_m[:, k] / 1e6), "group": i,
                        "dash": True})
        charts.append({"id": "carriage_stiffness", "title": "carriage stiffness (dashed: "
                       "lateral)", "ylabel": "stiffness (N/µm)", "series": ser})
    if scr:
        charts.append({"id": "screw_loads", "title": "axial load of each ball screw "
                       "(tension positive)", "ylabel": "axial load (N)",
                       "series": [{"name": sweep.joint_names[k], "y": col(sweep.load_N[:, k]),
                                   "group": i} for i, k in enumerate(scr)]})
        charts.append({"id": "screw_stiffness", "title": "axial stiffness of each ball screw",
                       "ylabel": "axial stiffness (N/µm)",
                       "series": [{"name": sweep.joint_names[k],
                                   "y": col(sweep.stiffness_N_per_m[:, k] / 1e6), "group": i}
                                  for i, k in enumerate(scr)]})
    if sweep.compliance_m_per_N is not None:
        with np.errstate(divide="ignore"):
            kst = 1.0 / np.asarray(sweep.compliance_m_per_N) / 1e6
        charts.append({"id": "point_stiffness", "title": f"static and minimum dynamic "
                       f"stiffness at {sweep.point} (dashed: dynamic)",
                       "ylabel": "stiffness (N/µm)",
                       "series": [{"name": f"static {d}", "y": col(kst[:, i]), "group": i}
                                  for i, d in enumerate("xyz")]
                       + [{"name": f"dynamic {d}", "group": i, "dash": True,
                           "y": col(np.asarray(sweep.dynamic_stiffness_N_per_m)[:, i] / 1e6)}
                          for i, d in enumerate("xyz")]})
    return {"axes": list(sweep.axes),
            "xlabel": axis_label[x] if x is not None else "pose number",
            "x": col(xs), "slices": slice_list, "charts": charts,
            "n_poses": len(coords), "stiffness": sweep.stiffness.value}


def _sig(x, digits: int = 5):
    """JSON-safe number rounded to ``digits`` significant digits (smaller pages)."""
    x = _finite(x)
    return None if x is None else float(f"{x:.{digits}g}")


def _frf_data(res) -> dict | None:
    """Magnitude (m/N, log-log) and phase (deg) of the FRF's direct pairs (else of every
    pair, at most :data:`MAX_FRF_PAIRS`), the minimum dynamic stiffness of each direct
    channel marked on the magnitude at its frequency (``1 / k_min``)."""
    if res is None:
        return None
    from ..analysis.frf import dynamic_stiffness

    f = np.asarray(res.frequency_hz, float)
    ins = [c.name for c in res.inputs]
    pairs = [(o, ins.index(c.name)) for o, c in enumerate(res.outputs) if c.name in ins]
    if not pairs:
        pairs = [(o, i) for o in range(len(res.outputs)) for i in range(len(res.inputs))]
    pairs = pairs[:MAX_FRF_PAIRS]
    mag, phase = [], []
    for g, (o, i) in enumerate(pairs):
        h = np.asarray(res.H[o, i])
        name = (res.outputs[o].name if res.outputs[o].name == res.inputs[i].name
                else f"{res.outputs[o].name} / {res.inputs[i].name}")
        with np.errstate(invalid="ignore"):
            mag.append({"name": name, "group": g, "y": [_sig(x) for x in np.abs(h)]})
            phase.append({"name": name, "group": g,
                          "y": [_sig(x, 4) for x in np.degrees(np.angle(h))]})
    ds = dynamic_stiffness(res)
    marks = [{"x": d.frequency_hz, "y": 1.0 / d.min_N_per_m,
              "label": f"{d.channel.name}: {d.min_N_per_m / 1e6:.4g} N/µm"}
             for d in ds if d.min_N_per_m > 0]
    charts = [
        {"id": "frf_magnitude", "title": "receptance magnitude (dots: the minimum dynamic "
         "stiffness of each direct channel, at 1 / k_min)", "ylabel": "|H| (m/N)",
         "logx": True, "logy": True, "series": mag, "marks": marks},
        {"id": "frf_phase", "title": "receptance phase", "ylabel": "phase (deg)",
         "logx": True, "series": phase}]
    return {"x": [_sig(x, 7) for x in f], "xlabel": "frequency (Hz)",
            "slices": [{"label": "all", "poses": list(range(len(f)))}], "charts": charts,
            "method": res.method,
            "dynamic_stiffness": [
                {"channel": d.channel.name, "min_N_per_m": _finite(d.min_N_per_m),
                 "frequency_hz": _finite(d.frequency_hz), "mode": d.mode,
                 "mode_frequency_hz": None if d.mode_frequency_hz is None
                 else _finite(d.mode_frequency_hz)} for d in ds]}


def _thin(n: int, most: int) -> np.ndarray:
    """At most ``most`` indices of ``n`` samples, evenly spaced, first and last kept."""
    if n <= most:
        return np.arange(n)
    return np.unique(np.linspace(0, n - 1, most).round().astype(int))


def _transient_data(inputs: ReportInputs, anchors_dofs=None) -> dict | None:
    """The tracking error (µm) of each output point against time, and the playback: at
    most :data:`PLAYBACK_FRAMES` times, each with the body frames at the commanded pose
    and the anchors' elastic motion since t = 0 (``basis @ modal``), scaled together to a
    largest translation of 1."""
    tr = inputs.transient
    if tr is None:
        return None
    time = np.asarray(tr.time, float)
    keep = _thin(time.size, TRANSIENT_PLOT_SAMPLES)
    err = np.asarray(tr.error, float)[keep] * 1e6
    dyn = np.asarray(tr.dynamic_error, float)[keep] * 1e6
    charts = []
    for p, name in enumerate(tr.points):
        series = [{"name": f"{d} error", "group": i, "y": [_sig(x, 4) for x in err[:, p, i]]}
                  for i, d in enumerate("xyz")]
        series += [{"name": f"{d} dynamic (sag removed)", "group": i, "dash": True,
                    "y": [_sig(x, 4) for x in dyn[:, p, i]]} for i, d in enumerate("xyz")]
        charts.append({"id": f"tracking_{name}", "title": f"tracking error at {name}: where "
                       "it is minus where the command puts it (dashed: beyond the static sag)",
                       "ylabel": "error (µm)", "series": series})
    peak = {name: _finite(np.max(np.linalg.norm(np.asarray(tr.dynamic_error)[:, p], axis=1),
                                 initial=0.0))
            for p, name in enumerate(tr.points)}
    out = {"x": [_sig(x, 7) for x in time[keep]], "xlabel": "time (s)",
           "slices": [{"label": "all", "poses": list(range(len(keep)))}], "charts": charts,
           "axes": list(tr.axes), "points": list(tr.points), "duration_s": float(time[-1]),
           "peak_dynamic_error_m": peak, "playback": None}
    red = tr.reduced
    if red is None or anchors_dofs is None or tr.modal is None:
        return out
    st, model = inputs.structure, inputs.model
    basis = np.asarray(red.basis, float)
    r = basis.shape[1]
    modal_ = np.asarray(tr.modal, float)[:, :r]
    base = dict(inputs.views[0].pose)
    command = np.asarray(tr.command, float).reshape(time.size, len(tr.axes))
    frames_out, motions = [], []
    q0 = basis @ modal_[0]
    for k in _thin(time.size, PLAYBACK_FRAMES):
        pose = check_pose(model, base | {a: float(command[k, i]) for i, a in
                                         enumerate(tr.axes)})
        fr = body_frames(model, pose)
        q = basis @ modal_[k] - q0
        rot = dof_rotations(st, fr)
        q = rotate_dofs(rot, q) if rot else q
        col = np.concatenate([q, [0.0]])
        motions.append(col[anchors_dofs])
        frames_out.append((_sig(time[k], 7), [[1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0]] + [
            [_sig(x, 9) for x in (*fr[n].R.ravel(), *fr[n].t)] for n in st.parts]))
    peak_m = float(max(np.max(np.linalg.norm(m[:, :3], axis=1), initial=0.0)
                       for m in motions))
    scale = 1.0 / peak_m if peak_m > 0 else 1.0
    out["playback"] = {
        "time": [t for t, _ in frames_out], "frames": [f for _, f in frames_out],
        "motion": [_f32(m * scale) for m in motions], "peak_m": peak_m}
    return out


# ------------------------------------------------------------------------------ page

def _e(x) -> str:
    return html.escape(str(x), quote=True)


def _table(head: list[str], rows: list[list[str]], cls: str = "") -> str:
    h = "".join(f"<th>{_e(x)}</th>" for x in head)
    body = "".join("<tr>" + "".join(f"<td>{c}</td>" for c in r) + "</tr>" for r in rows)
    return f'<table class="{cls}"><thead><tr>{h}</tr></thead><tbody>{body}</tbody></table>'


def _summary_html(inputs: ReportInputs) -> str:
    s = inputs.summary
    bodies = _table(["body", "type", "mass (kg)"],
                    [[_e(b["name"]), _e(b["type"]), f"{b['mass_kg']:.3f}"] for b in s["bodies"]]
                    + [["<b>total</b>", "", f"<b>{s['total_mass_kg']:.3f}</b>"]])
    joints = _table(["joint", "type", "carriages"],
                    [[_e(j["name"]), _e(j["type"]), _e(", ".join(j.get("carriages", [])))]
                     for j in s["joint_details"]])
    rows = []
    for a in s["axes"]:
        rot = a["type"] == "rotary"
        lo, hi = (math.degrees(a["min"]), math.degrees(a["max"])) if rot else (a["min"], a["max"])
        unit = "deg" if rot else "m"
        rows.append([_e(a["name"]), _e(a["type"]), f"{lo:g} … {hi:g} {unit}",
                     _e(", ".join(a["moves"])), _e(a["on"])])
    axes = _table(["axis", "type", "travel", "moves", "on"], rows)
    poses = "".join(f"<li>{_e(pose_text(inputs.model, v.pose))}</li>" for v in inputs.views)
    sw = inputs.sweep
    sweep_text = ""
    if sw is not None:
        x, others, single = _sweep_axes(sw)
        over = [sw.axes[k] for k in ([] if x is None else [x]) + others]
        held = {sw.axes[k]: float(sw.poses[0][k]) for k in single} | dict(sw.fixed)
        sweep_text = (f"<p>sweep: {len(sw.poses)} poses over {_e(', '.join(over) or 'no axis')}"
                      + (f" (others held at {_e(pose_text(inputs.model, held))})"
                         if held else "") + f"; {sw.n_modes} tracked modes, "
                      f"{_e(sw.stiffness.value)} joint stiffness</p>")
    return (f'<div class="grid3"><div><h3>bodies</h3>{bodies}</div>'
            f'<div><h3>joints</h3>{joints}</div><div><h3>axes</h3>{axes}'
            f'<p>degrees of freedom: <b id="dof">{s["dof"]}</b></p>'
            f'<p>points: {_e(", ".join(s["points"]) or "none")}</p></div></div>'
            f"<h3>poses evaluated</h3><ul>{poses}</ul>{sweep_text}")


def _warnings_html(inputs: ReportInputs) -> str:
    if not inputs.warnings:
        return '<p class="ok">no warnings</p>'
    return '<ul class="warnings">' + "".join(f"<li>{_e(w)}</li>"
                                             for w in inputs.warnings) + "</ul>"


def _share_cell(v) -> str:
    if v is None or not math.isfinite(v):
        return '<span class="na">–</span>'
    pct = 100.0 * v
    return (f'<div class="bar" style="--w:{max(0.0, min(pct, 100.0)):.1f}%">'
            f"<span>{pct:.0f}</span></div>")


def _modes_html(inputs: ReportInputs) -> str:
    out = []
    for k, view in enumerate(inputs.views):
        sh = view.shares
        m = view.modes
        cols = list(sh.bodies) + list(dict.fromkeys(sh.joint_groups))
        rows = []
        for i in range(len(m.frequency_hz)):
            d = sh.strain_by_joint(i)
            share = [None if m.rigid[i] else d.get(c if c in d else f"{c} (joint)")
                     for c in cols]
            rows.append([str(i + 1), f"{m.frequency_hz[i]:.2f}",
                         _e(m.labels[i] if m.labels else ""),
                         *[_share_cell(v) for v in share]])
        head = ["mode", "frequency (Hz)", "label"] + cols
        out.append(f'<h3>modes at {_e(pose_text(inputs.model, view.pose))} — strain-energy '
                   f"share (%) per body and joint</h3>" + _table(head, rows, "shares"))
        if k == 0 and m.solver:
            out.append(f'<p class="small">{m.n_dof} DOF, solver: {_e(m.solver)}</p>')
    return "".join(out)


def _frf_html(frf: dict | None) -> str:
    if frf is None:
        return ('<p class="small">no FRF in this report (pass <code>frf=</code> to '
                "<code>report_html</code>)</p>")
    rows = []
    for d in frf["dynamic_stiffness"]:
        k = d["min_N_per_m"]
        mode = "" if d["mode"] is None else (
            f"{d['mode']} ({d['mode_frequency_hz']:.2f} Hz)"
            if d["mode_frequency_hz"] is not None else str(d["mode"]))
        rows.append([_e(d["channel"]), "–" if k is None else f"{k / 1e6:.4g}",
                     "–" if d["frequency_hz"] is None else f"{d['frequency_hz']:.2f}", mode])
    table = (_table(["channel", "minimum dynamic stiffness (N/µm)", "at (Hz)", "nearest mode"],
                    rows, "dynstiff") if rows else
             '<p class="small">no direct channel: no dynamic stiffness</p>')
    return f'<p class="small">method: {_e(frf["method"])}</p>{table}'


def _transient_html(tr: dict | None) -> str:
    if tr is None:
        return ('<p class="small">no transient in this report (run <code>machdyn simulate '
                "... --out DIR</code>)</p>")
    peaks = ", ".join(f"{_e(p)} {1e6 * v:.4g} µm" for p, v in
                      tr["peak_dynamic_error_m"].items() if v is not None)
    play = ("choose <b>transient playback</b> in the mode list of the 3D view to watch the "
            "structure move" if tr["playback"] else
            "no playback in the 3D view (the run keeps no reduced model)")
    return (f'<p>{_e(", ".join(tr["axes"]))} moved over {tr["duration_s"]:.4g} s; largest '
            f"dynamic tracking error: {peaks or '–'}; {play}.</p>")


def _template() -> str:
    return resources.files(__package__).joinpath("report_template.html").read_text("utf-8")


def _three() -> str:
    base = resources.files(__package__).joinpath("vendor")
    code = base.joinpath("three.bundle.min.js").read_text("utf-8")
    return code.replace("</script", "<\\/script")


def _json(data) -> str:
    text = json.dumps(data, separators=(",", ":"), allow_nan=False)
    return text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")


def render(inputs: ReportInputs) -> str:
    """The page of ``inputs`` (computed by :func:`report_inputs`) as HTML text."""
    scene = _scene(inputs)
    dofs = scene.pop("_anchor_dofs")
    data = {"title": inputs.title, "three": THREE_VERSION, "scene": scene,
            "sweep": _sweep_data(inputs.model, inputs.sweep), "frf": _frf_data(inputs.frf),
            "transient": _transient_data(inputs, dofs)}
    page = _template()
    parts = {
        "__TITLE__": _e(inputs.title),
        "__SOURCE__": _e(inputs.model.source),
        "__SUMMARY__": _summary_html(inputs),
        "__WARNINGS__": _warnings_html(inputs),
        "__N_WARNINGS__": str(len(inputs.warnings)),
        "__MODES__": _modes_html(inputs),
        "__FRF__": _frf_html(data["frf"]),
        "__TRANSIENT__": _transient_html(data["transient"]),
        "__THREE_VERSION__": THREE_VERSION,
    }
    for k, v in parts.items():
        page = page.replace(k, v)
    # the big blocks last, so that no placeholder text inside them is replaced
    head, rest = page.split("/*__THREE_JS__*/", 1)
    mid, tail = rest.split("__DATA_JSON__", 1)
    return head + _three() + mid + _json(data) + tail


def report_html(model: Model, pose=None, sweep=None, n_modes: int = 8, *,
                stiffness: Stiffness = Stiffness.LOAD, gravity=None, loads=None,
                notes=(), title: str | None = None, frf=None, transient=None) -> str:
    """One self-contained HTML page of ``model``: its summary, every warning, the modes at
    ``pose`` (one pose ``{axis: m or rad}``, a list of poses, or None: the sweep's first,
    middle and last pose, else home) with their strain-energy shares and an animated 3D
    view, and the plots of ``sweep`` (a :class:`~machdyn.analysis.sweep.SweepResult`) when
    given, the FRF's magnitude and phase with ``frf``, and the tracking error and playback
    of ``transient``. Arguments as in :func:`report_inputs`."""
    return render(report_inputs(model, pose, sweep, n_modes, stiffness=stiffness,
                                gravity=gravity, loads=loads, notes=notes, title=title,
                                frf=frf, transient=transient))


def write_report(path, model: Model, pose=None, sweep=None, n_modes: int = 8,
                 **kwargs) -> Path:
    """Write :func:`report_html` to ``path`` (a file, or a folder to hold ``report.html``);
    returns the file written."""
    target = Path(path)
    if target.is_dir():
        target = target / "report.html"
    text = report_html(model, pose, sweep, n_modes, **kwargs)
    target.write_text(text, encoding="utf-8")
    return target
