"""``machdyn check`` at the ends of the travel: does the machine hold together everywhere?

Loading a model checks it at the home pose; whether every carriage, nut and joint stays on
its body, and whether anything is free to move (a mechanism), depends on the pose. This
module places the machine at the ends of every axis' travel and reports both, as plain data.
"""

from __future__ import annotations

import itertools

from ..errors import MachdynError
from ..model.core import Model
from ..placement import place
from ..preparation import prepare
from ..structure import Structure
from ..system import assemble

#: At most this many poses: every combination of the axes' ends (2**6 = 64 for six axes);
#: with more axes, each axis at its two ends with the others at home.
MAX_POSES = 64


def end_poses(model: Model, max_poses: int = MAX_POSES) -> tuple[list[dict[str, float]], str]:
    """The poses to check and how they were chosen (``"combinations"``, ``"each axis"`` or
    ``"home"`` when the model has no axes)."""
    ends = [(a.name, sorted({float(a.min), float(a.max)})) for a in model.axes]
    if not ends:
        return [{}], "home"
    count = 1
    for _, values in ends:
        count *= len(values)
    if count <= max_poses:
        names = [n for n, _ in ends]
        return ([dict(zip(names, combo)) for combo in itertools.product(*(v for _, v in ends))],
                "combinations")
    return [{name: v} for name, values in ends for v in values], "each axis"


def mechanisms_at(structure: Structure, placement) -> list[str]:
    """Free motions (mechanisms) of the structure at a placement, in words, with every
    joint holding what it can hold (its law's reference stiffness: a carriage without
    preload holds its load directions once loaded)."""
    from ..mechanism import free_motions

    system = assemble(structure, placement)
    if system.n_free == 0:
        return []
    refs = [c.law.reference_stiffness() for c in placement.connections]
    return list(free_motions(system, refs).sentences)


def check_poses(model: Model, structure: Structure | None = None,
                max_poses: int = MAX_POSES) -> list[dict]:
    """Place ``model`` at the ends of its travel (:func:`end_poses`) and report per pose.

    Each entry is ``{"pose": {axis: m}, "problems": [str], "mechanisms": [str]}``:
    ``problems`` are the reasons the machine cannot be placed there (a carriage, nut, joint
    or point off its body, a nut beyond its shaft), ``mechanisms`` the motions nothing holds.
    Never raises for those; they are the report.
    """
    structure = structure or prepare(model)
    report = []
    for pose in end_poses(model, max_poses)[0]:
        entry: dict = {"pose": dict(pose), "problems": [], "mechanisms": []}
        try:
            placement = place(structure, pose)
            entry["pose"] = dict(placement.pose)
            entry["mechanisms"] = mechanisms_at(structure, placement)
        except MachdynError as exc:
            entry["problems"].append(str(exc))
        report.append(entry)
    return report


def modal_bodies(model: Model) -> list[dict]:
    """What each modal body is, as plain data in SI units: ``name``, ``source``, ``mass_kg``,
    ``centre_m`` (centre of mass at the home pose), ``inertia_kg_m2`` (3 x 3, about the
    centre, global axes), ``interface_nodes``, ``modal_coordinates``, and for a body that
    machdyn reduced from a mesh ``patches``: what each interface point took
    (:func:`machdyn.fe.coupling.patch_summary`: ``kind``, ``nodes`` (count), ``node_set``
    and ``set_nodes``, ``radius_m``, ``area_m2``) with its point ``at_m``; a body from a
    bundle or condensed by substructure records none (empty list)."""
    from ..model.core import ModalBody

    out = []
    for b in model.bodies:
        if not isinstance(b, ModalBody):
            continue
        r = b.reduced
        patches = [dict(p, at_m=[float(v) for v in x])
                   for p, x in zip(getattr(r, "patches", ()) or (), r.nodes)]
        out.append({"name": b.name, "source": str(r.source), "mass_kg": float(r.mass),
                    "centre_m": [float(v) for v in r.centre],
                    "inertia_kg_m2": [[float(v) for v in row] for row in r.inertia],
                    "interface_nodes": len(r.nodes), "modal_coordinates": int(r.n_modes),
                    "patches": patches})
    return out
