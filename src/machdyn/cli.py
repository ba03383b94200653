"""The ``machdyn`` command: parse, call the library, print. No physics here."""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import sys
import warnings

import numpy as np

from .errors import MachdynError
from .examples import example_path
from .model.limits import MAX_FREQUENCY_HZ, MAX_MAGNITUDE

# The library is imported where a command uses it, so that ``--help`` and a bad option cost
# no more than argparse and numpy.


def load(path):
    from .model.loader import load as _load

    return _load(path)


def modal(*args, **kw):
    from .analysis.modal import modal as _modal

    return _modal(*args, **kw)


def place(*args, **kw):
    from .placement import place as _place

    return _place(*args, **kw)


def prepare(*args, **kw):
    from .preparation import prepare as _prepare

    return _prepare(*args, **kw)


def modal_summary(*args, **kw):
    from .summary import modal_summary as _modal_summary

    return _modal_summary(*args, **kw)


def model_summary(*args, **kw):
    from .summary import model_summary as _model_summary

    return _model_summary(*args, **kw)


class UsageError(MachdynError):
    """A command-line argument is malformed."""


#: Most poses one sweep may have (docs/model-format.md, "Limits").
MAX_SWEEP_POSES = 1_000_000


def _float(text: str, option: str, what: str) -> float:
    """A finite number from the command line; NaN and infinity are refused."""
    try:
        v = float(text)
    except ValueError:
        raise UsageError(f"{option}: {text.strip()!r} {what} is not a number") from None
    if not math.isfinite(v):
        raise UsageError(f"{option}: {text.strip()!r} {what} is not a finite number")
    if abs(v) > MAX_MAGNITUDE:
        raise UsageError(f"{option}: {text.strip()!r} {what} is beyond ±{MAX_MAGNITUDE:.0e}, "
                         "the largest number machdyn reads")
    return v


def check_out(folder: str) -> None:
    """Before any work: an ``--out`` folder that cannot be written fails at once."""
    from .io.atomic import OutputError
    from .io.outdir import check_folder

    try:
        check_folder(folder)
    except OutputError as exc:
        raise OutputError(f"--out: {exc}") from None


def write_out(folder: str, files: dict) -> list[str]:
    """:func:`~machdyn.io.outdir.write_folder` of ``files``, its errors named ``--out``."""
    from .io.atomic import OutputError
    from .io.outdir import write_folder

    try:
        return write_folder(folder, files)
    except OutputError as exc:
        raise OutputError(f"--out: {exc}") from None


def _position(text: str, option: str, what: str, rotary: bool | None) -> float:
    """A position from the command line in SI units: a number (m, or rad on a rotary axis)
    or one with a unit (``0.25m``, ``250mm``; ``30deg``, ``0.5rad`` on a rotary axis)."""
    from .units import parse_value

    t = text.strip()
    try:
        float(t)
    except ValueError:
        pass
    else:
        return _float(t, option, what)
    if rotary is None:  # no such axis: the caller reports it
        rotary = any(t.endswith(u) for u in ("deg", "rad", "°"))
    try:
        v = parse_value(t, rotary, "")
    except ValueError as exc:
        raise UsageError(f"{option}: {t!r} {what} is not"
                         f"{str(exc).split(' is not', 1)[1]}") from None
    return _float(repr(v), option, what)


def _rotary(model) -> dict[str, bool]:
    return {a.name: a.rotary for a in getattr(model, "axes", ())}


def _unit_word(rotary: bool | None) -> str:
    return "rad, or e.g. 30deg" if rotary else "metres"


def parse_pose(text: str | list[str] | None, model=None) -> dict[str, float]:
    """``"X=0.2,B=30deg"`` -> ``{"X": 0.2, "B": 0.5236}`` (m, rad): a rotary axis of
    ``model`` takes angles in rad or with a unit. A list (a repeated ``--pose``) is read as
    one pose; an axis given twice is an error."""
    pose: dict[str, float] = {}
    if not text:
        return pose
    if isinstance(text, (list, tuple)):
        text = ",".join(text)
    rot = _rotary(model)
    for item in text.split(","):
        name, sep, value = item.partition("=")
        name = name.strip()
        if not sep or not name:
            raise UsageError(f"--pose: {item!r} is not AXIS=VALUE (e.g. --pose X=0.2,Z=-0.1 "
                             "or B=30deg)")
        if name in pose:
            raise UsageError(f"--pose: axis {name!r} is given twice")
        pose[name] = _position(value, "--pose",
                               f"for axis {name!r} ({_unit_word(rot.get(name))})",
                               rot.get(name))
    return pose


def parse_axis(text: str, model=None) -> tuple[str, np.ndarray]:
    """``"X=-0.4:0.4:41"`` (start:stop:count), ``"X=-0.4,0,0.4"`` or
    ``"B=-90deg:90deg:37"`` -> name, values (m, or rad for a rotary axis of ``model``)."""
    name, sep, spec = text.partition("=")
    name = name.strip()
    if not sep or not name or not spec:
        raise UsageError(f"--axis: {text!r} is not AXIS=START:STOP:COUNT or AXIS=V1,V2,... "
                         "(e.g. --axis X=-0.4:0.4:41 or --axis B=-90deg:90deg:37)")
    option = f"--axis {name}"
    rotary = _rotary(model).get(name)
    unit = _unit_word(rotary)
    if ":" not in spec:
        return name, np.array([_position(v, option, f"(a position in {unit})", rotary)
                               for v in spec.split(",")])
    parts = spec.split(":")
    try:
        if len(parts) != 3:
            raise ValueError
        count = int(parts[2])
    except ValueError:
        raise UsageError(f"{option}: {spec!r} is not START:STOP:COUNT (numbers, count a whole "
                         f"number) or a comma-separated list of positions in {unit}") from None
    start = _position(parts[0], option, f"(START, {unit})", rotary)
    stop = _position(parts[1], option, f"(STOP, {unit})", rotary)
    if count < 1:
        raise UsageError(f"{option}: the count must be >= 1, got {count}")
    if count > MAX_SWEEP_POSES:
        raise UsageError(f"{option}: {count:,} positions, more than the limit of "
                         f"{MAX_SWEEP_POSES:,} poses per sweep")
    return name, np.linspace(start, stop, count)


def sweep_axes(texts: list[str], model=None) -> dict[str, np.ndarray]:
    """The ``--axis`` options as axis -> positions; the grid's size is checked first."""
    axes: dict[str, np.ndarray] = {}
    size = 1
    for text in texts:
        name, values = parse_axis(text, model)
        if name in axes:
            raise UsageError(f"--axis: axis {name!r} is given twice; give all its positions "
                             "in one --axis")
        axes[name] = values
        size *= len(values)
        if size > MAX_SWEEP_POSES:
            raise UsageError(f"--axis: the grid has more than {MAX_SWEEP_POSES:,} poses, the "
                             "limit for one sweep ("
                             + " x ".join(f"{len(v):,}" for v in axes.values()) + ")")
    return axes


def _numbers(text: str, sizes: tuple[int, ...], what: str, expect: str) -> np.ndarray:
    try:
        v = np.array([float(x) for x in text.split(",")])
    except ValueError:
        v = np.zeros(0)
    if v.size not in sizes:
        raise UsageError(f"{what}: {text!r} must be {expect}")
    if not np.all(np.isfinite(v)):
        raise UsageError(f"{what}: {text!r} must be finite numbers, not NaN or infinity")
    if np.any(np.abs(v) > MAX_MAGNITUDE):
        raise UsageError(f"{what}: {text!r} has a number beyond ±{MAX_MAGNITUDE:.0e}, the "
                         "largest number machdyn reads")
    return v


def operating_inputs(args):
    """``(Stiffness, gravity or None, point loads or None)`` from the shared options."""
    from .analysis.operating import Stiffness

    loads = None
    if args.force:
        loads = {args.at: _numbers(args.force, (3, 6), "--force", "3 numbers FX,FY,FZ (N) or "
                                   "6 with moments MX,MY,MZ (N m)")}
    gravity = None
    if args.gravity is not None:
        gravity = _numbers(args.gravity, (3,), "--gravity",
                           "3 numbers GX,GY,GZ (m/s^2), e.g. 0,0,-9.81")
    return Stiffness(args.stiffness), gravity, loads


def check_force_point(model, args) -> None:
    """``--at``, the point of ``--force``, names a point of ``model`` (checked whether or not
    the joints depend on the load, so that a misspelt point is never ignored)."""
    if args.force:
        _check_point(model, args.at, "--at")


def available_cores() -> int:
    """Cores this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def worker_count(jobs: int) -> int:
    """``--jobs`` checked, and capped at the available cores (with a note on stderr)."""
    if jobs < 1:
        raise UsageError(f"--jobs must be >= 1, got {jobs}")
    cores = available_cores()
    if jobs > cores:
        print(f"machdyn: note: --jobs {jobs} is more than the {cores} available cores; "
              f"using {cores}", file=sys.stderr)
        return cores
    return jobs


def warn(text: str) -> None:
    print(f"machdyn: warning: {text}", file=sys.stderr)


#: Modal damping ratio taken when neither the model nor --zeta gives any damping.
DEFAULT_ZETA = 0.02


def model_damping(model, zeta: float | None):
    """The damping of a command: the model's ``damping:`` section, its modal part replaced
    by ``--zeta`` where given; a model with no damping at all takes ``DEFAULT_ZETA`` (with
    a note on stderr)."""
    if zeta is not None:
        if not (math.isfinite(zeta) and 0 <= zeta < 1):
            raise UsageError(f"--zeta must be a damping ratio in [0, 1), got {zeta}")
        return model.damping.with_modal(zeta)
    if model.damping.is_empty and not _spring_dampers(model):
        print(f"machdyn: note: {model.source} has no damping section; modal damping "
              f"zeta = {DEFAULT_ZETA:g} is taken for every mode (--zeta sets another)",
              file=sys.stderr)
        return model.damping.with_modal(DEFAULT_ZETA)
    return model.damping


def _spring_dampers(model) -> bool:
    """Whether a spring of ``model`` has dampers of its own (its ``damping`` field)."""
    from .model.core import SpringJoint

    return any(isinstance(j, SpringJoint) and any(getattr(j.law, "damping", ()))
               for j in model.joints)


def damping_text(model, damping) -> str:
    """:meth:`Damping.describe`, naming the springs' own dampers where they act too."""
    text = damping.describe()
    if damping.law_damping and _spring_dampers(model):
        return "spring dampers" if text == "undamped" else f"{text}; spring dampers"
    return text


def _model(path: str | None):
    """The model file ``path`` (None: the built-in example); its plausibility warnings and
    the loader's own warnings go to stderr."""
    from .model.plausibility import check, format_warning

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        model = load(example_path() if path is None else path)
    for w in caught:
        warn(f"{model.source}: {w.message}")
    found = [format_warning(model, w) for w in check(model)]
    for text in found:
        warn(text)
    return model, found


def cmd_check(args) -> int:
    from .analysis.check import check_poses, end_poses, modal_bodies

    model, found = _model(args.model)
    structure = prepare(model)
    info = model_summary(model, structure)
    poses = check_poses(model, structure)
    info["warnings"] = found
    info["modal_bodies"] = modal_bodies(model)
    info["poses_checked"] = end_poses(model)[1]
    info["poses"] = poses
    if args.json:
        print(json.dumps(info, indent=2))
        return 0
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    con = Console()
    con.print(f"[bold]{escape(info['model'])}[/bold]  ({escape(info['source'])})  valid")
    t = Table("body", "type", "mass (kg)", title=f"{len(info['bodies'])} bodies")
    for b in info["bodies"]:
        t.add_row(escape(b["name"]), b["type"], f"{b['mass_kg']:.3f}")
    t.add_row("total", "", f"{info['total_mass_kg']:.3f}", style="bold")
    con.print(t)
    t = Table("joint", "type", "carriages", title=f"{len(info['joints'])} joints")
    for j in info["joint_details"]:
        t.add_row(escape(j["name"]), j["type"], escape(", ".join(j.get("carriages", []))))
    con.print(t)
    t = Table("axis", "type", "moves", "on", "min", "max", title=f"{len(info['axes'])} axes")
    for a in info["axes"]:
        rot = a.get("type") == "rotary"
        lo, hi = ((f"{np.degrees(a['min']):g} deg", f"{np.degrees(a['max']):g} deg") if rot
                  else (f"{a['min']:g} m", f"{a['max']:g} m"))
        t.add_row(escape(a["name"]), a.get("type", "linear"), escape(", ".join(a["moves"])),
                  escape(a["on"]), lo, hi)
    con.print(t)
    for mb in info["modal_bodies"]:
        # shown to 1 nm and 1e-9 of the largest inertia (the JSON has every digit)
        c = [round(v, 9) + 0.0 for v in mb["centre_m"]]
        inertia = np.asarray(mb["inertia_kg_m2"])
        scale = float(np.abs(inertia).max()) or 1.0
        inertia = np.round(inertia / scale, 9) * scale + 0.0
        con.print(f"modal body [bold]{escape(mb['name'])}[/bold]: {mb['mass_kg']:.6g} kg, "
                  f"centre of mass ({c[0]:.6g}, {c[1]:.6g}, {c[2]:.6g}) m, "
                  f"{mb['interface_nodes']} interface points, {mb['modal_coordinates']} "
                  "modal coordinates")
        con.print("  inertia about the centre of mass, global axes (kg m^2): "
                  + "; ".join(" ".join(f"{v:.6g}" for v in row) for row in inertia))
        if not mb["patches"]:
            con.print("  interface patches: not recorded (matrices from a bundle, or condensed "
                      "by substructure)")
            continue
        t = Table("interface", "kind", "nodes", "taken from", "radius (m)", "area (m^2)",
                  title=f"interface patches of {escape(mb['name'])}")
        for p in mb["patches"]:
            of = (f"{p['node_set']} ({p['set_nodes']} nodes)" if p["set_nodes"] is not None
                  else p["node_set"])
            t.add_row(escape(p["name"]), p["kind"], str(p["nodes"]), escape(of),
                      "-" if p["radius_m"] is None else f"{p['radius_m']:.6g}",
                      f"{p['area_m2']:.4g}")
        con.print(t)
    con.print(f"degrees of freedom: {info['dof']}")
    how = {"combinations": "every combination of the axes' ends",
           "each axis": "each axis at both ends, the others at home",
           "home": "the home pose (no axes)"}[info["poses_checked"]]
    bad = [p for p in poses if p["problems"] or p["mechanisms"]]
    con.print(f"poses checked: {len(poses)} ({how}); "
              + (f"{len(bad)} with problems" if bad else "all hold together"))
    for p in bad:
        where = _pose_text(p["pose"], model)
        for text in p["problems"]:
            con.print(f"[red]at {escape(where)}:[/red] {escape(text)}")
        for text in p["mechanisms"]:
            con.print(f"[yellow]mechanism at {escape(where)}:[/yellow] {escape(text)}")
    return 0


def _pose_text(pose: dict[str, float], model=None) -> str:
    from .units import pose_text

    return pose_text(model, pose)


def cmd_modes(args) -> int:
    from .analysis.operating import system_at

    if args.zeta is not None and not args.damped:
        raise UsageError("--zeta belongs with --damped (the undamped modes take no damping)")
    stiffness, gravity, loads = operating_inputs(args)
    model, _ = _model(args.model)
    check_force_point(model, args)
    model = condensed(model, args)
    pose = parse_pose(args.pose, model)
    structure = prepare(model)
    placement = place(structure, pose)
    system = system_at(structure, placement, stiffness, gravity, loads)
    result = modal(system, n=args.n)
    info = modal_summary(result)
    from .analysis.energy import energy_shares

    shares = energy_shares(system, result)
    for i, m in enumerate(info["modes"]):
        m.update(shares.as_dict(i))
        m["most_strain_energy"] = None if m["rigid"] else shares.largest_strain(i)
    for text in result.warnings:
        warn(text)
    if args.damped:
        info["damped_modes"] = _damped_modes(model, system, result, args.zeta)
    if args.json:
        print(json.dumps(info, indent=2))
        return 0
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    con = Console()
    where = _pose_text(info["pose"], model) if info["pose"] else "no axes"
    t = Table("mode", "frequency (Hz)", "label", "most strain energy",
              title=escape(f"{model.name}: modes at {where} ({info['dof']} DOF, "
                           f"{info['solver']})"))
    for m in info["modes"]:
        top = m["most_strain_energy"]
        where_e = "" if top is None else f"{top} ({100 * m['strain_energy'][top]:.0f} %)"
        t.add_row(str(m["index"]), f"{m['frequency_hz']:.2f}", escape(m["label"]),
                  escape(where_e))
    con.print(t)
    for text in info["mechanisms"]:
        con.print(f"[yellow]mechanism:[/yellow] {escape(text)}")
    if args.damped:
        d = info["damped_modes"]
        t = Table("mode", "damped frequency (Hz)", "natural frequency (Hz)",
                  "damping ratio (%)", title=escape(f"complex modes ({d['damping']})"))
        for m in d["modes"]:
            t.add_row(str(m["index"]), f"{m['frequency_hz']:.2f}",
                      f"{m['natural_frequency_hz']:.2f}", f"{100 * m['damping_ratio']:.3g}")
        con.print(t)
        if d["overdamped"]:
            con.print(f"{d['overdamped']} overdamped motions (real roots)")
    return 0


def _damped_modes(model, system, modes, zeta) -> dict:
    """The complex modes of ``system`` with the model's damping (``--zeta`` in place of its
    modal part), as many as it has elastic undamped modes."""
    from .analysis.damping import complex_modes

    damping = model_damping(model, zeta)
    n = int(np.count_nonzero(~modes.rigid))
    cm = complex_modes(system, damping, modes=modes, n=n)
    return {"damping": damping_text(model, damping),
            "overdamped": int(np.count_nonzero(cm.real_roots < 0)),
            "modes": [{"index": i + 1, "frequency_hz": float(cm.frequency_hz[i]),
                       "natural_frequency_hz": float(cm.natural_frequency_hz[i]),
                       "damping_ratio": float(cm.damping_ratio[i])}
                      for i in range(cm.frequency_hz.size)]}


def cmd_static(args) -> int:
    from .analysis.operating import Stiffness, system_at
    from .analysis.stiffness import stiffness_dict

    gravity = None if args.gravity is None else _numbers(
        args.gravity, (3,), "--gravity", "3 numbers GX,GY,GZ (m/s^2), e.g. 0,0,-9.81")
    force = None if not args.force else _numbers(
        args.force, (3,), "--force", "3 numbers FX,FY,FZ (N), e.g. 0,0,-1000")
    model, _ = _model(args.model)
    structure = prepare(model)
    placement = place(structure, parse_pose(args.pose, model))
    system = system_at(structure, placement, Stiffness(args.stiffness), gravity)
    info = stiffness_dict(system, args.at, args.relative_to, force=force, gravity=gravity)
    if args.json:
        print(json.dumps(info, indent=2))
        return 0
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    rel = f" relative to {info['relative_to']}" if info["relative_to"] else ""
    cols = ["direction", "compliance (µm/N)", "stiffness (N/µm)", "under gravity (µm)"]
    if force is not None:
        cols.append("under the force (µm)")
    t = Table(*cols, title=escape(f"{model.name}: static stiffness at {info['point']}{rel}, "
                                  f"{_pose_text(info['pose'], model)}"))
    for d in ("x", "y", "z"):
        k = info["stiffness_N_per_um"][d]
        row = [d, f"{info['diagonal_um_per_N'][d]:.5g}", "inf" if k is None else f"{k:.4g}",
               f"{1e6 * info['gravity_deflection_m'][d]:.4g}"]
        if force is not None:
            row.append(f"{1e6 * info['force_deflection_m'][d]:.4g}")
        t.add_row(*row)
    Console().print(t)
    return 0


def cmd_frf(args) -> int:
    from .analysis.damping import has_body_damping
    from .analysis.frf import dynamic_stiffness, point_frf
    from .analysis.operating import Stiffness, linearised
    from .io.frf_output import frf_files

    if args.out is not None:
        check_out(args.out)
    if not (args.fmax > 0 and np.isfinite(args.fmax)):
        raise UsageError(f"--fmax must be a frequency > 0 (Hz), got {args.fmax}")
    if args.fmax > MAX_FREQUENCY_HZ:
        raise UsageError(f"--fmax {args.fmax:g} Hz is beyond {MAX_FREQUENCY_HZ:g} Hz, the "
                         "highest frequency machdyn computes a response to (far above the "
                         "structural modes of any machine tool; docs/model-format.md, "
                         "'Limits')")
    if not 1 <= args.lines <= 100_000:
        raise UsageError(f"--lines must be 1 ... 100000, got {args.lines}")
    dirs = [d.strip() for d in args.dir.split(",")]
    for i, d in enumerate(dirs):
        if d not in ("x", "y", "z", "rx", "ry", "rz"):
            raise UsageError(f"--dir: {d!r} is not one of x, y, z, rx, ry, rz")
        if d in dirs[:i]:
            raise UsageError(f"--dir: {d!r} is given twice in {args.dir!r}")
    response = args.response_at or args.at
    if args.relative_to is not None and args.relative_to in (args.at, response):
        same = "--at" if args.relative_to == args.at else "--response-at"
        raise UsageError(f"--relative-to {args.relative_to!r} is the point of {same}: "
                         "relative to itself every response is 0 "
                         + ("(the force and its opposite cancel)" if same == "--at" else
                            "(the point does not move against itself)")
                         + "; give a second point, e.g. the workpiece's")
    model, _ = _model(args.model)
    damping = model_damping(model, args.zeta)
    structure = prepare(model)
    placement = place(structure, parse_pose(args.pose, model))
    system, _ = linearised(structure, placement, Stiffness(args.stiffness))
    modes = modal(system, n=args.modes, label=False)
    method = "direct" if args.method == "direct" or has_body_damping(system) or any(
        damping.joint_coefficients(c) is not None for c in placement.connections) else "modal"
    result = point_frf(system, args.at, dirs, response_at=args.response_at,
                       relative_to=args.relative_to, fmax_hz=args.fmax, lines=args.lines,
                       method=method, damping=damping, modes=modes)
    written = []
    if args.out:
        written = write_out(args.out, frf_files(result, placement.points))
    if args.json:
        print(json.dumps(result.to_json() | {"damping": damping_text(model, damping)}))
        return 0
    from rich.console import Console
    from rich.table import Table

    t = Table("channel", "min dynamic stiffness (N/µm)", "at (Hz)", "nearest mode (Hz)",
              title=f"{model.name}: FRF at {args.at}, {_pose_text(placement.pose, model)} "
                    f"({method}; {damping_text(model, damping)}; 0 ... {args.fmax:g} Hz, "
                    f"{args.lines} lines)")
    for d in dynamic_stiffness(result, modes.frequency_hz):
        t.add_row(d.channel.name, f"{d.min_N_per_m / 1e6:.4g}", f"{d.frequency_hz:.1f}",
                  "" if d.mode_frequency_hz is None else f"{d.mode_frequency_hz:.1f}")
    Console().print(t)
    if args.out:
        print(f"wrote {len(written)} files to {args.out}: {', '.join(written)}")
    return 0


def cmd_sweep(args) -> int:
    from .analysis.operating import Stiffness
    from .analysis.sweep import grid
    from .io.sweep_output import sweep_files, sweep_json

    if args.out is not None:
        check_out(args.out)
    jobs = worker_count(args.jobs)
    stiffness, gravity, loads = operating_inputs(args)
    model, _ = _model(args.model)
    check_force_point(model, args)
    model = condensed(model, args)
    axes = sweep_axes(args.axis or [], model)
    if not axes:
        if args.model is None:
            axes = {"X": np.linspace(-0.4, 0.4, 41)}  # paper 000's saddle positions
        elif model.axes:
            a = model.axes[0]
            axes = {a.name: np.linspace(a.min, a.max, 21)}
        else:
            raise UsageError("the model has no axes to sweep")
    fixed = parse_pose(args.pose, model)
    both = sorted(set(fixed) & set(axes))
    if both:
        raise UsageError(f"axis {both[0]!r} is given by --pose and by --axis; give it once")
    poses = [fixed | p for p in grid(axes)]
    compare_ideal = bool(args.out) and stiffness is Stiffness.LOAD
    if args.point is not None or args.zeta is not None:
        damping = model_damping(model, args.zeta)
    else:
        damping = model.damping
    if not 0.0 < args.basis_tol < 1.0:
        raise UsageError(f"--basis-tol must lie between 0 and 1, got {args.basis_tol}")
    kw = dict(n=args.n, stiffness=stiffness, loads=loads, gravity=gravity, jobs=jobs,
              compare_ideal=compare_ideal, point=args.point, damping=damping,
              basis=args.basis, basis_tol=args.basis_tol)
    if args.dask is not None:  # also --dask '' (an error, not the serial run)
        from .analysis.executors import DaskExecutor

        if args.jobs != 1:
            raise UsageError("--dask and --jobs exclude each other: the cluster's workers "
                             "are the jobs")
        with DaskExecutor.from_spec(args.dask) as ex:
            if any(n > 1 for n in ex.worker_blas_threads().values()):
                warn("dask workers run several BLAS threads; start them with "
                     "OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 (else results may differ in "
                     "the last bits)")
            result = _run_sweep(model, poses, kw | dict(jobs=ex.n_workers, executor=ex),
                                quiet=args.json)
    else:
        result = _run_sweep(model, poses, kw, quiet=args.json)
    for text in result.warnings:
        warn(text)
    written = []
    if args.out:
        from .report.html import report_html

        files = sweep_files(result)
        files["report.html"] = report_html(model, sweep=result, n_modes=args.n,
                                           stiffness=stiffness, gravity=gravity,
                                           loads=loads).encode()
        written = write_out(args.out, files)
    if args.json:
        print(json.dumps(sweep_json(result)))
        return 0
    _print_sweep(result)
    if args.out:
        print(f"wrote {len(written)} files to {args.out}: {', '.join(written)}")
    return 0


def cmd_report(args) -> int:
    from .analysis.operating import Stiffness
    from .analysis.sweep import grid
    from .io.atomic import write_bytes
    from .report.html import report_html

    if args.out is not None:
        check_out(args.out)
    stiffness, gravity, loads = operating_inputs(args)
    model, _ = _model(args.model)
    fixed = parse_pose(args.pose, model)
    result, view = None, fixed
    if args.axis:
        axes = sweep_axes(args.axis, model)
        both = sorted(set(fixed) & set(axes))
        if both:
            raise UsageError(f"axis {both[0]!r} is given by --pose and by --axis; give it once")
        kw = dict(n=args.n, stiffness=stiffness, loads=loads, gravity=gravity,
                  jobs=worker_count(args.jobs), compare_ideal=stiffness is Stiffness.LOAD)
        result = _run_sweep(model, [fixed | p for p in grid(axes)], kw, quiet=args.json)
        for text in result.warnings:
            warn(text)
        view = None  # the 3D view at the sweep's first, middle and last pose
    page = report_html(model, pose=view, sweep=result, n_modes=args.n, stiffness=stiffness,
                       gravity=gravity, loads=loads).encode()
    if args.out is not None:
        write_out(args.out, {"report.html": page})
        path = os.path.join(args.out, "report.html")
    else:
        path = "report.html"
        write_bytes(path, page)
    if args.json:
        print(json.dumps({"report": path, "bytes": len(page)}))
    else:
        print(f"wrote {path} ({len(page) / 1e3:.0f} kB): open it in a browser (works offline)")
    return 0


def _run_sweep(model, poses, kw: dict, quiet: bool):
    from .analysis.sweep import sweep

    if quiet or not sys.stderr.isatty():
        return sweep(model, poses, **kw)
    from rich.progress import Progress

    with Progress(transient=True) as bar:
        task = bar.add_task(f"{len(poses)} poses", total=len(poses))
        return sweep(model, poses, progress=lambda k: bar.update(task, completed=k), **kw)


def _print_sweep(result) -> None:
    from rich.console import Console
    from rich.table import Table

    con = Console()
    rot = [result.axis_units.get(a) == "rad" for a in result.axes]
    t = Table(*[f"{a} ({'deg' if r else 'm'})" for a, r in zip(result.axes, rot)],
              *[f"{c + 1} (Hz)" for c in range(result.n_modes)],
              title=f"natural frequencies over {len(result.poses)} poses, joints: "
                    f"{result.stiffness.value} (columns are modes tracked by MAC)")
    for p in range(len(result.poses)):
        t.add_row(*[f"{np.degrees(v) if r else v:g}" for v, r in zip(result.poses[p], rot)],
                  *[f"{f:.1f}" for f in result.frequency_hz[p]])
    con.print(t)
    con.print("modes at the first pose: " + "; ".join(
        f"{c + 1} {lab}" for c, lab in enumerate(result.labels[0])))
    con.print(f"operating point: {result.iterations.min()}-{result.iterations.max()} Newton "
              "iterations per pose")
    if result.basis_note:
        con.print(f"modes: {result.basis_note}")
    if result.bound is not None:
        solved = int(np.count_nonzero(result.exact))
        con.print(f"certified: {len(result.poses) - solved} poses from the basis (largest "
                  f"bound on a frequency's relative error {result.bound.max():.1e}), "
                  f"{solved} solved exactly")
    car = [j for j, k in enumerate(result.joint_kinds) if k == "carriage"]
    if car:
        t = Table("carriage", "load min (N)", "load max (N)", "stiffness min (N/µm)",
                  "stiffness max (N/µm)", title="carriages over the sweep (normal direction)")
        for j in car:
            t.add_row(result.joint_names[j], f"{result.load_N[:, j].min():.0f}",
                      f"{result.load_N[:, j].max():.0f}",
                      f"{result.stiffness_N_per_m[:, j].min() / 1e6:.1f}",
                      f"{result.stiffness_N_per_m[:, j].max() / 1e6:.1f}")
        con.print(t)


# -- transient simulation and state-space models -------------------------------------------

#: Without --duration a run lasts until this long (s) after the motion ends.
SETTLE_TIME = 0.5
#: A run keeps at most this many steps in memory (more are thinned before the summary).
MAX_STORED_STEPS = 1_000_000
#: A move (and each waypoint interval) lasts at least this many steps of --dt.
MIN_MOVE_STEPS = 10
#: Times of --t (s) and the motion limits --v, --a, --j (SI; rotary axes in rad) lie
#: within these bounds: beyond them a machine axis is not what is meant.
MAX_TIME = 1.0e5
MOTION_LIMITS = {"--v": (1.0e3, "m/s, or rad/s on a rotary axis"),
                 "--a": (1.0e5, "m/s^2, or rad/s^2 on a rotary axis"),
                 "--j": (1.0e8, "m/s^3, or rad/s^3 on a rotary axis")}


def parse_move(text: str, model) -> tuple[str, float, float]:
    """``"X=0:0.5"`` or ``"B=0:90deg"`` -> axis, start, stop (m, or rad on a rotary axis)."""
    name, sep, spec = text.partition("=")
    name = name.strip()
    parts = spec.split(":")
    if not sep or not name or len(parts) != 2:
        raise UsageError(f"--move: {text!r} is not AXIS=START:STOP (e.g. --move X=0:0.5 or "
                         "--move B=0:90deg)")
    rot = _rotary(model)
    if name not in rot:
        raise UsageError(f"--move: unknown axis {name!r}; the model's axes are "
                         f"{list(rot) or 'none'}")
    unit = _unit_word(rot[name])
    start = _position(parts[0], f"--move {name}", f"(START, {unit})", rot[name])
    stop = _position(parts[1], f"--move {name}", f"(STOP, {unit})", rot[name])
    return name, start, stop


def parse_times(text: str) -> tuple[float, float | None]:
    """``"0.5:1.5"`` -> (0.5, 1.5), ``"0.5"`` -> (0.5, None) (s); T0 >= 0, T1 > T0."""
    parts = text.split(":")
    if len(parts) > 2:
        raise UsageError(f"--t: {text!r} is not T0 or T0:T1 (s), e.g. --t 0.5:1.5")
    t0 = _float(parts[0], "--t", "(T0, s)")
    t1 = _float(parts[1], "--t", "(T1, s)") if len(parts) == 2 else None
    if t0 < 0:
        raise UsageError(f"--t: the move cannot start before the run does: T0 = {t0:g} s "
                         "must be >= 0")
    if t1 is not None and not t1 > t0:
        raise UsageError(f"--t: T1 = {t1:g} s must be later than T0 = {t0:g} s")
    for name, t in (("T0", t0), ("T1", t1)):
        if t is not None and t > MAX_TIME:
            raise UsageError(f"--t: {name} = {t:g} s is later than {MAX_TIME:g} s, the "
                             "longest run this command takes")
    return t0, t1


def _check_move_time(profiles: dict, dt: float, option: str) -> None:
    """Every move lasts at least :data:`MIN_MOVE_STEPS` steps of ``dt``, and so does every
    waypoint interval: a shorter one is not resolved by the time step."""
    for axis, p in profiles.items():
        if hasattr(p, "times"):
            gaps = np.diff(p.times)
            what = [f"waypoint interval {i + 1} of axis {axis}" for i in range(gaps.size)]
        elif p.stop != p.start:
            gaps, what = np.array([p.t1 - p.t0]), [f"the move of axis {axis}"]
        else:
            continue
        short = np.flatnonzero(gaps < MIN_MOVE_STEPS * dt)
        if short.size:
            i = int(short[0])
            raise UsageError(f"{option}: {what[i]} lasts {gaps[i]:.6g} s, less than "
                             f"{MIN_MOVE_STEPS} steps of --dt {dt:g} s; give a longer one "
                             "or a smaller --dt")


def _limit(value: float | None, option: str, unit: str) -> float | None:
    if value is not None and not (math.isfinite(value) and value > 0):
        raise UsageError(f"{option} must be a limit > 0 ({unit}), got {value:g}")
    top = MOTION_LIMITS.get(option, (math.inf,))[0]
    if value is not None and value > top:
        raise UsageError(f"{option} {value:g} is beyond what a machine axis does: give at "
                         f"most {top:g} ({unit})")
    return value


def _check_travel(model, fixed: dict, axis: str, values, option: str) -> None:
    from .errors import PoseError
    from .placement import check_pose

    for v in values:
        try:
            check_pose(model, fixed | {axis: float(v)})
        except PoseError as exc:
            raise UsageError(f"{option}: {exc}") from None


def move_profiles(args, model, fixed: dict) -> tuple[dict, str]:
    """The axes' profiles (axis -> profile, SI) from --move/--t/--profile/--v/--a/--j or
    --waypoints, and the name of their kind; every position checked against the travel."""
    from .motion import Ramp, SCurve, Trapezoid, read_waypoints, synchronise

    limits_given = any(x is not None for x in (args.v, args.a, args.j))
    if args.waypoints is not None:
        if args.move or args.t is not None or args.profile is not None or limits_given:
            raise UsageError("--waypoints gives the whole motion; leave out --move, --t, "
                             "--profile, --v, --a and --j")
        try:
            profiles = read_waypoints(args.waypoints)
        except ValueError as exc:
            raise UsageError(f"--waypoints: {exc}") from None
        _check_move_time(profiles, args.dt, f"--waypoints {args.waypoints}")
        rot = _rotary(model)
        for axis, wp in profiles.items():
            if axis not in rot:
                raise UsageError(f"--waypoints: {args.waypoints}: unknown axis {axis!r}; the "
                                 f"model's axes are {list(rot) or 'none'}")
            if axis in fixed:
                raise UsageError(f"axis {axis!r} is given by --pose and by --waypoints; "
                                 "give it once")
            # the waypoints and the spline between them (it may overshoot them)
            t = np.linspace(wp.t0, wp.t1, 2001)
            _check_travel(model, fixed, axis, np.concatenate([wp.positions, wp.position(t)]),
                          f"--waypoints {axis}")
            if wp.t1 > MAX_TIME:
                raise UsageError(f"--waypoints: {args.waypoints}: the last time "
                                 f"{wp.t1:g} s is later than {MAX_TIME:g} s, the longest "
                                 "run this command takes")
        return profiles, "waypoints"
    if not args.move:
        raise UsageError("no motion: give --move AXIS=START:STOP (with --t T0:T1) or "
                         "--waypoints FILE.csv")
    moves: dict[str, tuple[float, float]] = {}
    for text in args.move:
        axis, start, stop = parse_move(text, model)
        if axis in moves:
            raise UsageError(f"--move: axis {axis!r} is given twice")
        if axis in fixed:
            raise UsageError(f"axis {axis!r} is given by --pose and by --move; give it once")
        _check_travel(model, fixed, axis, (start, stop), f"--move {axis}")
        moves[axis] = (start, stop)
    if args.t is None:
        raise UsageError("--t is needed: the move's start and end T0:T1 (s), or its start T0 "
                         "with the limits --v and --a")
    t0, t1 = parse_times(args.t)
    kind = args.profile or "trapezoid"
    if kind == "ramp":
        if limits_given:
            raise UsageError("--v, --a and --j shape a trapezoid or an S-curve; a ramp is set "
                             "by --t T0:T1 alone")
        if t1 is None:
            raise UsageError("--profile ramp needs --t T0:T1, the start and end of the move")
        out = {a: Ramp(s, e, t0, t1) for a, (s, e) in moves.items()}
        _check_move_time(out, args.dt, "--t")
        return out, kind
    if not limits_given:
        if t1 is None:
            raise UsageError(f"--t {args.t}: a {kind} from T0 alone needs the limits --v and "
                             "--a" + (" and --j" if kind == "scurve" else "")
                             + "; or give its end, --t T0:T1")
        T = t1 - t0
        if T < MIN_MOVE_STEPS * args.dt:
            raise UsageError(f"--t {args.t}: the move "
                             f"lasts {T:.6g} s, less than {MIN_MOVE_STEPS} steps of --dt "
                             f"{args.dt:g} s; give a longer one or a smaller --dt")
        if kind == "scurve":
            return {a: SCurve(s, e, t0, t1, T / 3, T / 9) for a, (s, e) in moves.items()}, kind
        return {a: Trapezoid(s, e, t0, t1, T / 3) for a, (s, e) in moves.items()}, kind
    if t1 is not None:
        raise UsageError("--t T0:T1 and the limits --v/--a exclude each other: with limits the "
                         "move is time-optimal from T0 (give --t T0); without them it ends "
                         "at T1")
    if args.v is None or args.a is None:
        raise UsageError(f"a {kind} under limits needs both --v and --a"
                         + (" (and --j)" if kind == "scurve" else ""))
    if kind == "trapezoid" and args.j is not None:
        raise UsageError("--j (jerk limit) belongs with --profile scurve")
    if kind == "scurve" and args.j is None:
        raise UsageError("--profile scurve under limits needs --j, the jerk limit (m/s^3, or "
                         "rad/s^3 on a rotary axis)")
    v = _limit(args.v, "--v", "m/s, or rad/s on a rotary axis")
    a = _limit(args.a, "--a", "m/s^2, or rad/s^2 on a rotary axis")
    j = _limit(args.j, "--j", "m/s^3, or rad/s^3 on a rotary axis")
    try:
        profiles = synchronise(moves, t0, {ax: (v, a, j) for ax in moves}, kind)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    _check_move_time(profiles, args.dt, "--v/--a" + ("/--j" if kind == "scurve" else ""))
    if max(p.t1 for p in profiles.values()) > MAX_TIME:
        raise UsageError(f"the move under these limits ends after {MAX_TIME:g} s, the longest "
                         "run this command takes; give larger limits")
    return profiles, kind


def _default_point(model) -> str:
    names = [p.name for p in model.points]
    if not names:
        raise UsageError(f"{model.source} has no points; add a points: section (e.g. a tcp)")
    return "tcp" if "tcp" in names else names[0]


def _check_point(model, name: str, option: str) -> str:
    names = [p.name for p in model.points]
    if name not in names:
        raise UsageError(f"{option}: unknown point {name!r}; the model's points are "
                         f"{names or 'none'}")
    return name


def _profile_json(model, profiles: dict, kind: str) -> dict:
    out = {}
    for axis, p in profiles.items():
        unit = "rad" if model.axis(axis).rotary else "m"
        out[axis] = {"kind": kind, "unit": unit, "start": float(p.start),
                     "stop": float(p.stop), "t0_s": float(p.t0), "t1_s": float(p.t1)}
    return out


def cmd_simulate(args) -> int:
    """``machdyn simulate``: one move of the axes in time, summarised at a point.

    The move: ``--move AXIS=START:STOP`` (repeat for several axes) with ``--t``, or
    ``--waypoints FILE.csv``. ``--profile ramp`` needs ``--t T0:T1``. A trapezoid (the
    default) or an S-curve either has limits ``--v --a`` (``--j``) and is time-optimal from
    ``--t T0`` (several axes synchronised to end together), or it has ``--t T0:T1`` and no
    limits: then a trapezoid accelerates for a third of the time, cruises a third and
    brakes a third; an S-curve likewise, each acceleration phase split into equal thirds
    of rising, constant and falling acceleration (t_acc = T/3, t_jerk = T/9).
    """
    from .analysis.transient import simulate, summarise
    from .errors import PoseError
    from .io.transient_output import default_every, thinned, transient_files
    from .placement import check_pose

    if args.out is not None:
        check_out(args.out)
    if not (math.isfinite(args.dt) and args.dt > 0):
        raise UsageError(f"--dt must be a time step > 0 (s), got {args.dt:g}")
    if not (math.isfinite(args.tolerance) and args.tolerance > 0):
        raise UsageError(f"--tolerance must be > 0 (m), got {args.tolerance:g}")
    if args.every is not None and args.every < 1:
        raise UsageError(f"--every must be >= 1, got {args.every}")
    if args.modes < 1:
        raise UsageError(f"--modes must be >= 1, got {args.modes}")
    model, _ = _model(args.model)
    point = (_default_point(model) if args.point is None
             else _check_point(model, args.point, "--point"))
    if next(p for p in model.points if p.name == point).body == "ground":
        raise UsageError(f"the point {point} is on the ground, which neither moves nor "
                         "vibrates; give --point a point on a moved body")
    fixed = parse_pose(args.pose, model)
    try:
        check_pose(model, fixed)
    except PoseError as exc:
        raise UsageError(f"--pose: {exc}") from None
    profiles, kind = move_profiles(args, model, fixed)
    t_move = max(p.t1 for p in profiles.values())
    duration = t_move + SETTLE_TIME if args.duration is None else args.duration
    if not (math.isfinite(duration) and duration > 0):
        raise UsageError(f"--duration must be > 0 (s), got {duration:g}")
    if duration <= t_move:
        raise UsageError(f"--duration {duration:g} s ends before the move does (at "
                         f"{t_move:g} s); give a longer one to see it settle")
    if args.dt > duration / 10:
        raise UsageError(f"--dt {args.dt:g} s is more than a tenth of the run "
                         f"({duration:g} s)")
    damping = model_damping(model, args.zeta)
    drives = () if args.prescribed else None
    from .analysis.transient import MAX_STEPS, steps_for

    n_steps = steps_for(duration, args.dt)  # rounded up: the run covers the duration
    if n_steps > MAX_STEPS:
        raise UsageError(f"--duration {duration:g} s at --dt {args.dt:g} s is {n_steps:,} "
                         f"steps, more than the {MAX_STEPS:,} allowed; give a larger --dt")
    stored = max(1, math.ceil(n_steps / MAX_STORED_STEPS))
    kw = dict(dt=args.dt, drives=drives, damping=damping, points=(point,),
              n_modes=args.modes, fixed=fixed, every=stored)
    if args.json or not sys.stderr.isatty():
        res = simulate(model, profiles, duration, **kw)
    else:
        from rich.progress import Progress

        with Progress(transient=True) as bar:
            task = bar.add_task(f"{n_steps:,} steps", total=n_steps)
            res = simulate(model, profiles, duration,
                           progress=lambda k, n: bar.update(task, completed=k, total=n), **kw)
    summary = summarise(res, point=point, tolerance=args.tolerance)
    if not np.ptp(res.tcp_command[:, res.points.index(point)], axis=0).any():
        warn(f"the point {point} does not move with the commanded axes "
             f"({', '.join(profiles)}): its summary counts from t = 0 along x; give "
             "--point a point on a moved body")
    every = default_every(n_steps + 1) if args.every is None else args.every
    stride = max(1, round(every / stored))
    info = summary.as_dict() | {
        "model": model.name, "source": str(model.source),
        "motion": _profile_json(model, profiles, kind), "fixed_pose": fixed,
        "drives": list(res.drives), "prescribed": [a for a in res.axes if a not in res.drives],
        "damping": damping_text(model, damping), "duration_s": float(res.time[-1]),
        "dt_s": args.dt, "steps": n_steps, "basis_size": int(res.basis_size),
        "samples": int(res.samples), "stored_every": stored,
        "rows_every": stride * stored}
    written = []
    if args.out:
        units = {a.name: a.unit for a in model.axes}
        info["rows"] = int(thinned(res.time.size, stride).size)
        from .report.html import report_html

        files = transient_files(res, summary, info, units, every=stride)
        start = dict(fixed) | {a: float(res.command[0, i]) for i, a in enumerate(res.axes)}
        files["report.html"] = report_html(model, pose=start, transient=res).encode()
        written = write_out(args.out, files)
    if args.json:
        if args.out:
            info["files"] = [os.path.join(args.out, n) for n in written]
        print(json.dumps(info, indent=2))
        return 0
    _print_simulation(model, info)
    if args.out:
        print(f"wrote {len(written)} files to {args.out}: {', '.join(written)}")
    return 0


def _print_simulation(model, info: dict) -> None:
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    def um(x):
        return f"{1e6 * x:.4g}"

    moves = []
    for axis, m in info["motion"].items():
        rot = m["unit"] == "rad"
        a, b = ((f"{np.degrees(m['start']):g}", f"{np.degrees(m['stop']):g} deg") if rot
                else (f"{m['start']:g}", f"{m['stop']:g} m"))
        moves.append(f"{axis} {a} -> {b}")
    m0 = next(iter(info["motion"].values()))
    loop = ("closed-loop drives " + ", ".join(info["drives"]) if info["drives"]
            else "prescribed motion")
    title = (f"{model.name}: {'; '.join(moves)} ({m0['kind']}, {m0['t0_s']:g} ... "
             f"{max(m['t1_s'] for m in info['motion'].values()):g} s), point "
             f"{info['point']}; {loop}; {info['damping']}")
    con = Console()
    con.print(escape(title))
    t = Table("quantity", "value", "unit")
    settle = info["settling_time_s"]
    tol = f"{1e6 * info['tolerance_m']:g} µm"
    rows = [
        ("overshoot after the command stops",
         "the command had not stopped" if info["overshoot_m"] is None
         else um(info["overshoot_m"]), "" if info["overshoot_m"] is None else "µm"),
        (f"settling time to ± {tol}",
         "not within the run" if settle is None else f"{1e3 * settle:.4g}",
         "" if settle is None else "ms"),
        ("largest dynamic tracking error", um(info["max_tracking_error_m"]), "µm"),
        ("decay rate of the ring-down",
         "-" if info["decay_rate_per_s"] is None else f"{info['decay_rate_per_s']:.4g}",
         "" if info["decay_rate_per_s"] is None else "1/s"),
        ("ring-down frequency",
         "-" if info["ring_frequency_hz"] is None else f"{info['ring_frequency_hz']:.4g}",
         "" if info["ring_frequency_hz"] is None else "Hz"),
        ("final static deviation", um(info["final_m"]), "µm"),
        ("command stops at", f"{1e3 * info['end_of_command_s']:.5g}", "ms"),
        ("basis size", str(info["basis_size"]), "coordinates"),
        ("time step", f"{1e3 * info['dt_s']:.4g}", "ms"),
        ("steps", f"{info['steps']:,}", f"over {info['duration_s']:g} s"),
    ]
    for r in rows:
        t.add_row(*r)
    con.print(t)
    if info["decay_rate_per_s"] is None:
        print("(decay rate and ring-down frequency need three peaks of the ring-down)")


def _npz_path(text: str):
    from pathlib import Path

    from .io.atomic import OutputError

    path = Path(text)
    if path.suffix != ".npz":
        raise UsageError(f"--out: {text!r} must be a file name ending in .npz")
    if path.is_dir():
        raise OutputError(f"--out: {text!r} is a folder; give a file name ending in .npz")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise OutputError(f"--out: the folder {str(parent)!r} does not exist")
    return path


def _poles(a: np.ndarray, n: int = 10) -> list[dict]:
    """The ``n`` lowest poles of ``a`` (one of each complex pair): natural frequency (Hz)
    and damping ratio (None for a pole at 0, a rigid motion)."""
    lam = np.linalg.eigvals(a)
    scale = max(1.0, float(np.abs(lam).max()) if lam.size else 1.0)
    lam = lam[lam.imag >= -1e-9 * scale]
    lam = lam[np.argsort(np.abs(lam), kind="stable")][:n]
    out = []
    for z in lam:
        w = abs(z)
        rigid = w <= 1e-6 * scale
        out.append({"frequency_hz": 0.0 if rigid else float(w / (2 * np.pi)),
                    "damping_ratio": None if rigid else float(-z.real / w),
                    "real_per_s": float(z.real), "imag_rad_per_s": float(z.imag)})
    return out


def cmd_statespace(args) -> int:
    """``machdyn statespace``: the plant at a pose as x' = A x + B u, y = C x + D u."""
    import io as _io

    from .analysis.statespace import state_space
    from .io.atomic import write_bytes

    path = _npz_path(args.out)
    if args.modes < 1:
        raise UsageError(f"--modes must be >= 1, got {args.modes}")
    model, _ = _model(args.model)
    pose = parse_pose(args.pose, model)
    if args.at is None:
        at = "tcp" if any(p.name == "tcp" for p in model.points) else None
    elif args.at == "none":
        at = None
    else:
        at = _check_point(model, args.at, "--at")
    drives = () if args.prescribed else tuple(model.drives)
    if not drives and at is None:
        raise UsageError("no inputs: the model has no drives (or --prescribed) and no point "
                         "--at for a force")
    damping = model_damping(model, args.zeta)
    pts = () if at is None else (at,)
    try:
        ss = state_space(model, pose, drives=drives, force_points=pts, output_points=pts,
                         damping=damping, basis=args.basis, n_modes=args.modes)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    buf = _io.BytesIO()
    ss.save(buf)
    write_bytes(path, buf.getvalue())
    info = {"file": str(path), "model": model.name, "pose": ss.pose, "basis": args.basis,
            "damping": damping_text(model, damping), "states": int(ss.A.shape[0]),
            "inputs": [{"name": n, "unit": u} for n, u in zip(ss.inputs, ss.input_units)],
            "outputs": [{"name": n, "unit": u} for n, u in zip(ss.outputs, ss.output_units)],
            "poles": _poles(ss.A)}
    if args.json:
        print(json.dumps(info, indent=2))
        return 0
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    con = Console()
    where = _pose_text(ss.pose, model) if ss.pose else "no axes"
    con.print(escape(f"{model.name}: state-space model at {where} ({info['states']} "
                     f"states, basis {args.basis}; {info['damping']})"))
    t = Table("", "name", "unit")
    for k in info["inputs"]:
        t.add_row("input", escape(k["name"]), k["unit"])
    for k in info["outputs"]:
        t.add_row("output", escape(k["name"]), k["unit"])
    con.print(t)
    t = Table("pole", "natural frequency (Hz)", "damping ratio (%)",
              title="lowest poles of A (one of each complex pair)")
    for i, p in enumerate(info["poles"], 1):
        rigid = p["damping_ratio"] is None
        t.add_row(str(i), "0 (rigid motion)" if rigid else f"{p['frequency_hz']:.4g}",
                  "-" if rigid else f"{100 * p['damping_ratio']:.3g}")
    con.print(t)
    print(f"wrote {path}")
    return 0


# -- stability lobes ----------------------------------------------------------------------

#: the fields of a --process file (docs/chatter.md, "machdyn lobes")
PROCESS_FIELDS = ("teeth", "diameter", "kt", "kn", "immersion", "milling", "feed",
                  "tool_axis", "rpm")
#: at most this many spindle speeds
MAX_SPEEDS = 100_000
#: largest --process file (bytes; a cut has ten lines, a list of MAX_SPEEDS speeds fits)
MAX_PROCESS_BYTES = 1_000_000
# The physical ranges of the cut (docs/chatter.md, "Inputs"; docs/model-format.md,
# "Limits"): far beyond any real cutter, they stop a wrong unit or a typed-twice exponent.
#: teeth (inserts) of a cutter: a large face mill has about 50, a slitting saw 150
MAX_TEETH = 200
#: tool diameter (m): micro end mills of 10 um to face mills of 2 m
DIAMETER_RANGE_M = (1e-5, 2.0)
#: specific cutting force coefficients Kt, Kn (N/m^2): plastics about 1e8, aluminium 7e8,
#: steel 2e9, nickel alloys 3e9; a coefficient in N/mm^2 (700) is below the range
CUTTING_RANGE = (1e5, 1e11)
#: radial immersion a_e/D: from 1e-4 (1 um on a 10 mm tool) to 1 (a slot)
MIN_IMMERSION = 1e-4
#: axial depth of cut (m), --depth
DEPTH_RANGE_M = (1e-6, 1.0)
#: spindle speeds (rpm)
RPM_RANGE = (1.0, 1e6)
#: modes of a --modal tool: frequency (Hz), damping ratio, modal stiffness (N/m)
MODAL_FREQUENCY_RANGE = (1.0, 1e6)
MODAL_DAMPING_RANGE = (1e-5, 1.0)
MODAL_STIFFNESS_RANGE = (1e3, 1e13)
# Work and memory, checked before the lobes are computed:
#: modes of the tool point (--modal, --modes): the zero-order method holds 16 bytes per
#: mode and chatter frequency (up to 40,000), about 0.65 MB a mode
MAX_LOBES_MODES = 100
#: the semi-discretisation's work for each depth it tries, speeds x steps x (2n + 10)^3
#: for n modes: 3e-9 ... 1e-8 s a unit on one core (measured for 1 ... 100 modes, 40 and
#: 400 steps), so 1e10 is at most about 100 s, and a boundary takes some 20 to 30 depths;
#: n is the modes kept by --keep (for a map over poses, where they are known only at each
#: pose, --modes)
MAX_SDM_WORK = 1e10
#: bytes of the step matrices of one speed, 8 steps (2n + 2)^2; the exponentials of all
#: steps are formed at once, and the peak is about 15 such arrays (27 MB gave 0.38 GB)
MAX_SDM_SPEED_BYTES = 32e6
#: depths held by a map over poses: poses x speeds
MAX_MAP_VALUES = 10_000_000


def _num(v: float) -> str:
    """``7e8``, ``1e-5``, ``0.02``, ``200``: a number as people type it."""
    t = f"{v:.4g}" if 1e-3 <= abs(v) < 1e5 or v == 0 else f"{v:.3g}"
    if "e" in t:
        mant, exp = t.split("e")
        t = f"{mant}e{int(exp)}"
    return t


def _range_text(lo: float, hi: float, unit: str) -> str:
    return f"{_num(lo)} ... {_num(hi)}{' ' + unit if unit else ''}"


def parse_rpm(text, option: str = "--rpm") -> np.ndarray:
    """``"5000:25000:401"`` (START:STOP:COUNT) or ``"8000,12000"`` -> spindle speeds (rpm,
    each in :data:`RPM_RANGE`, at most :data:`MAX_SPEEDS`)."""
    t = str(text).strip()
    if ":" in t:
        parts = t.split(":")
        try:
            if len(parts) != 3:
                raise ValueError
            count = int(parts[2])
        except ValueError:
            raise UsageError(f"{option}: {t!r} is not START:STOP:COUNT (rpm, count a whole "
                             "number), e.g. 5000:25000:401") from None
        lo = _float(parts[0], option, "(START, rpm)")
        hi = _float(parts[1], option, "(STOP, rpm)")
        if not 1 <= count <= MAX_SPEEDS:
            raise UsageError(f"{option}: the count must be 1 ... {MAX_SPEEDS:,}, got {count}")
        if count > 1 and not hi > lo:
            raise UsageError(f"{option}: STOP {hi:g} rpm must be above START {lo:g} rpm")
        values = np.linspace(lo, hi, count)
    else:
        items = t.split(",")
        if len(items) > MAX_SPEEDS:
            raise UsageError(f"{option}: {len(items):,} spindle speeds, more than "
                             f"{MAX_SPEEDS:,}; give a range START:STOP:COUNT")
        values = np.array([_float(v, option, "(a spindle speed, rpm)") for v in items])
    if np.any(values <= 0):
        raise UsageError(f"{option}: spindle speeds must be > 0 rpm, got {t!r}")
    lo, hi = RPM_RANGE
    bad = values[(values < lo) | (values > hi)]
    if bad.size:
        raise UsageError(f"{option}: {bad[0]:g} rpm is outside {_range_text(lo, hi, 'rpm')}, "
                         "the spindle speeds machdyn computes lobes for")
    return values


def _vector(value, option: str) -> tuple[float, float, float]:
    if isinstance(value, str):
        v = _numbers(value, (3,), option, "3 numbers (machine frame), e.g. 1,0,0")
    else:
        try:
            if isinstance(value, (str, bytes)) or any(isinstance(x, bool) for x in value):
                raise TypeError
            v = np.array([float(x) for x in value])
        except (TypeError, ValueError, OverflowError):
            v = np.zeros(0)
        if v.size != 3 or not np.all(np.isfinite(v)) or np.any(np.abs(v) > MAX_MAGNITUDE):
            raise UsageError(f"{option}: {value!r} must be 3 finite numbers, e.g. [1, 0, 0]")
    if not np.any(v):
        raise UsageError(f"{option}: {value!r} is the zero vector; give a direction")
    return tuple(float(x) for x in v)


def _process_file(path: str) -> tuple[dict, dict]:
    """The fields of a ``--process`` file and the line of each: a regular UTF-8 file of at
    most :data:`MAX_PROCESS_BYTES`, read as model files are (repeated keys, ``010`` and
    nesting refused, with the line)."""
    from .io.inputs import read_text
    from .model.loader import ModelFileError, yaml_mapping

    text = read_text(path, "--process", MAX_PROCESS_BYTES)
    try:
        data, lines = yaml_mapping(text, str(path), "a --process file must be a mapping of "
                                   f"the fields {', '.join(PROCESS_FIELDS)}")
    except ModelFileError as exc:
        raise UsageError(f"--process {exc}") from None
    unknown = sorted(set(map(str, data)) - set(PROCESS_FIELDS))
    if unknown:
        line = lines.get((unknown[0],))
        raise UsageError(f"--process {path}{f':{line}' if line else ''}: unknown field(s) "
                         f"{', '.join(unknown)}; the fields are {', '.join(PROCESS_FIELDS)}")
    missing = [k for k in ("teeth", "diameter", "kt", "kn", "immersion", "milling")
               if k not in data]
    if missing:
        raise UsageError(f"--process {path}: missing {', '.join(missing)}")
    return data, lines


def _process_number(value, option: str, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise UsageError(f"{option}: {value!r} {what} is not a number")
    return _float(str(value), option, what)


def _in_range(v: float, where: str, lo: float, hi: float, unit: str, what: str,
              hint: str = "") -> float:
    if not lo <= v <= hi:
        raise UsageError(f"{where}: {_num(v)}{' ' + unit if unit else ''} is outside "
                         f"{_range_text(lo, hi, unit)}, {what}{hint}")
    return v


def _teeth(value, where: str) -> int:
    text = value if isinstance(value, str) else None
    if isinstance(value, int) and not isinstance(value, bool):
        n = value
    elif text is not None and text.strip().isdigit() and not (
            len(text.strip()) > 1 and text.strip().startswith("0")):
        n = int(text.strip())
    else:
        raise UsageError(f"{where}: teeth must be a whole number 1 ... {MAX_TEETH}, got "
                         f"{value!r}")
    if not 1 <= n <= MAX_TEETH:
        raise UsageError(f"{where}: {n} teeth is outside 1 ... {MAX_TEETH}, the teeth "
                         "(inserts) of a milling cutter")
    return n


_CUTTING_HINT = ("; give N/m² (aluminium about 7e8, steel about 2e9; 700 N/mm² is 7e8 "
                 "N/m²)")


def lobes_process(args):
    """``(Milling, rpm)`` from ``--process FILE`` or the options ``--teeth`` ...;
    ``--feed`` and ``--rpm`` given on the command line win over the file's. Every value is
    checked against its physical range (the constants above)."""
    from .analysis.chatter import Milling
    from .units import parse_value

    cut_opts = {"--teeth": args.teeth, "--diameter": args.diameter, "--kt": args.kt,
                "--kn": args.kn, "--immersion": args.immersion}
    given = [k for k, v in cut_opts.items() if v is not None]
    if args.up or args.down:
        given.append("--up" if args.up else "--down")
    if args.process is not None:
        if given:
            raise UsageError(f"--process gives the cut; leave out {', '.join(given)}")
        data, lines = _process_file(args.process)

        def where(field: str) -> str:
            line = lines.get((field,))
            return f"--process {args.process}{f':{line}' if line else ''}: {field}"

        milling_kind = str(data["milling"]).strip().lower()
        if milling_kind not in ("up", "down"):
            raise UsageError(f"{where('milling')} must be up or down, got "
                             f"{data['milling']!r}")
        teeth, diameter = data["teeth"], data["diameter"]
        kt, kn, imm = data["kt"], data["kn"], data["immersion"]
        down = milling_kind == "down"
        feed = data.get("feed", (1, 0, 0))
        axis = data.get("tool_axis", (0, 0, 1))
        rpm_text = data.get("rpm")
    else:
        missing = [k for k, v in cut_opts.items() if v is None]
        if not (args.up or args.down):
            missing.append("--up or --down")
        if missing:
            raise UsageError("the cut: give --process FILE.yaml, or all of --teeth, "
                             "--diameter, --kt, --kn, --immersion and --up or --down "
                             f"(missing {', '.join(missing)})")

        def where(field: str) -> str:
            return f"--{field}"

        teeth, diameter, kt, kn, imm = (args.teeth, args.diameter, args.kt, args.kn,
                                        args.immersion)
        down, feed, axis, rpm_text = bool(args.down), (1, 0, 0), (0, 0, 1), None
    teeth = _teeth(teeth, where("teeth"))
    try:
        if isinstance(diameter, bool) or not isinstance(diameter, (int, float, str)):
            raise ValueError(f"diameter {diameter!r} is not a number (m) or a length such "
                             "as 10mm")
        d = parse_value(float(diameter) if _is_number(str(diameter)) else str(diameter),
                        False, "diameter")
    except ValueError as exc:
        raise UsageError(f"{where('diameter')}: {exc}") from None
    _in_range(d, where("diameter"), *DIAMETER_RANGE_M, "m", "the diameters of milling "
              "cutters", " (give metres, or a length with its unit such as 10mm)")
    kt = _process_number(kt, where("kt"), "(N/m^2)")
    _in_range(kt, where("kt"), *CUTTING_RANGE, "N/m²", "the specific cutting force "
              "coefficients of real materials", _CUTTING_HINT)
    kn = _process_number(kn, where("kn"), "(N/m^2)")
    if kn != 0:
        _in_range(kn, where("kn"), *CUTTING_RANGE, "N/m²", "the specific cutting force "
                  "coefficients of real materials (or 0)", _CUTTING_HINT)
    imm = _process_number(imm, where("immersion"), "(a_e/D)")
    if not MIN_IMMERSION <= imm <= 1:
        raise UsageError(f"{where('immersion')}: the radial immersion a_e/D must be in "
                         f"[{MIN_IMMERSION:g}, 1], got {imm:g} (0.5 is half immersion, 1 a "
                         "slot)")
    if args.feed is not None:
        feed = args.feed
    feed = _vector(feed, "--feed" if args.feed is not None else where("feed"))
    axis = _vector(axis, where("tool_axis"))
    try:
        milling = Milling(teeth, d, kt, kn, imm, down, feed, axis)
    except MachdynError as exc:
        cut = "the cut" if args.process is None else f"--process {args.process}"
        raise UsageError(f"{cut}: {exc}") from None
    if args.rpm is not None:
        rpm = parse_rpm(args.rpm)
    elif rpm_text is not None:
        if isinstance(rpm_text, (list, tuple)):
            rpm_text = ",".join(map(str, rpm_text))
        rpm = parse_rpm(rpm_text, where("rpm"))
    else:
        rpm = parse_rpm("5000:25000:401")
    return milling, rpm


def parse_modal(text: str):
    """``--modal "922,0.011,1.34e6;x:1500,0.02,5e7"`` -> ModalDynamics: each mode
    ``F_HZ,ZETA,K_N_PER_M``, along x (``x:``), y (``y:``) or, without a prefix, one such
    mode along each of x and y (a symmetric tool); at most :data:`MAX_LOBES_MODES`, each
    within the ranges ``MODAL_*_RANGE``."""
    from .analysis.chatter import ModalDynamics

    xs, ys = [], []
    items = [i.strip() for i in str(text).split(";") if i.strip()]
    if len(items) > MAX_LOBES_MODES:
        raise UsageError(f"--modal: {len(items):,} modes, more than {MAX_LOBES_MODES}, the "
                         "most a tool point may have (docs/chatter.md, 'Inputs')")
    for item in items:
        where, sep, spec = item.partition(":")
        if not sep:
            where, spec = "", item
        where = where.strip().lower()
        if where not in ("", "x", "y"):
            raise UsageError(f"--modal: {item!r}: the direction prefix is x: or y:, got "
                             f"{where!r}")
        v = _numbers(spec, (3,), "--modal", "F_HZ,ZETA,K_N_PER_M (Hz, damping ratio, N/m), "
                     "e.g. 922,0.011,1.34e6, optionally after x: or y:")
        f, z, k = (float(a) for a in v)
        if not f > 0:
            raise UsageError(f"--modal: {item!r}: the frequency must be > 0 Hz")
        if not 0 < z < 1:
            raise UsageError(f"--modal: {item!r}: the damping ratio must be in (0, 1)")
        if not k > 0:
            raise UsageError(f"--modal: {item!r}: the stiffness must be > 0 N/m")
        _in_range(f, f"--modal: {item!r}: the frequency", *MODAL_FREQUENCY_RANGE, "Hz",
                  "the natural frequencies of a tool point")
        lo, hi = MODAL_DAMPING_RANGE
        if not lo <= z < hi:
            raise UsageError(f"--modal: {item!r}: the damping ratio {z:g} is outside "
                             f"[{lo:g}, {hi:g}) (0.02 is 2 %)")
        _in_range(k, f"--modal: {item!r}: the stiffness", *MODAL_STIFFNESS_RANGE, "N/m",
                  "the modal stiffnesses of a tool point", " (give N/m: 50 N/µm is 5e7)")
        if where in ("", "x"):
            xs.append((f, z, k))
        if where in ("", "y"):
            ys.append((f, z, k))
    if not xs and not ys:
        raise UsageError("--modal: give at least one mode F_HZ,ZETA,K_N_PER_M")
    if len(xs) + len(ys) > MAX_LOBES_MODES:
        raise UsageError(f"--modal: {len(xs) + len(ys)} modes (an unprefixed mode counts "
                         f"along x and y), more than {MAX_LOBES_MODES}, the most a tool "
                         "point may have")
    return ModalDynamics.from_directions(x=xs, y=ys)


def _check_work(method: str, speeds: int, steps: int, modes: int, what: str) -> None:
    """Before the lobes are computed: the semi-discretisation's work and memory for
    ``modes`` modes (:data:`MAX_SDM_WORK`, :data:`MAX_SDM_SPEED_BYTES`)."""
    if method != "sdm":
        return
    work = speeds * steps * (2 * modes + 10) ** 3
    if work > MAX_SDM_WORK:
        raise UsageError(
            f"--method sdm: {speeds:,} speeds x {steps} steps x (2 n + 10)^3 with n = {modes} "
            f"{what} is {_num(work)}, more than {_num(MAX_SDM_WORK)}, the limit of the "
            "semi-discretisation's work (about 100 s for each depth tried); give fewer "
            "--rpm speeds, fewer --steps or fewer modes (--keep, --modes)")
    nbytes = 8 * steps * (2 * modes + 2) ** 2
    if nbytes > MAX_SDM_SPEED_BYTES:
        raise UsageError(
            f"--method sdm: the step matrices of one speed, 8 bytes x {steps} steps x "
            f"(2 n + 2)^2 with n = {modes} {what}, would take {nbytes / 1e6:.0f} MB, more "
            f"than {MAX_SDM_SPEED_BYTES / 1e6:.0f} MB, the limit; give fewer --steps or "
            "fewer modes (--keep, --modes)")


def _milling_json(m) -> dict:
    return {"teeth": m.teeth, "diameter_m": m.diameter_m, "kt_N_per_m2": m.kt_N_per_m2,
            "kn_N_per_m2": m.kn_N_per_m2, "radial_immersion": m.radial_immersion,
            "milling": "down" if m.down_milling else "up",
            "feed_direction": list(m.feed_direction), "tool_axis": list(m.tool_axis)}


def _depth_option(text: str | None) -> float | None:
    from .units import parse_value

    if text is None:
        return None
    try:
        v = parse_value(float(text) if _is_number(text) else text, False, "--depth")
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    if not (math.isfinite(v) and v > 0):
        raise UsageError(f"--depth must be an axial depth > 0 (m, or e.g. 2mm), got {text!r}")
    return _in_range(v, "--depth", *DEPTH_RANGE_M, "m", "the axial depths of cut",
                     " (give metres, or a depth with its unit such as 2mm)")


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def cmd_lobes(args) -> int:
    """``machdyn lobes``: stability lobes at a pose, over poses, or of a tool alone."""
    from .analysis.chatter import dominant_modes
    from .analysis.lobes_map import LobeOptions, compute_lobes, lobes_map, pose_dynamics
    from .io.lobes_output import lobes_files, lobes_map_files, lobes_map_json
    from .io.uff import read_uff58

    if args.out is not None:
        check_out(args.out)
    if args.steps < 4:
        raise UsageError(f"--steps must be >= 4 steps per tooth period, got {args.steps}")
    if args.steps > 400:
        raise UsageError(f"--steps {args.steps} is more than 400 steps per tooth period")
    if not 1 <= args.modes <= MAX_LOBES_MODES:
        raise UsageError(f"--modes must be 1 ... {MAX_LOBES_MODES}, got {args.modes}")
    if not (math.isfinite(args.keep) and 0 <= args.keep < 1):
        raise UsageError(f"--keep must be a fraction in [0, 1), got {args.keep}")
    depth = _depth_option(args.depth)
    if not args.axis and (depth is not None or args.jobs != 1):
        raise UsageError(f"{'--depth' if depth is not None else '--jobs'} belongs with "
                         "--axis (lobes over poses)")
    milling, rpm = lobes_process(args)
    free = args.modal is not None or args.uff is not None
    lmap = None
    info: dict = {"process": _milling_json(milling), "method": args.method}
    if free:
        if args.modal is not None and args.uff is not None:
            raise UsageError("--modal and --uff exclude each other: give the tool's modes or "
                             "its measured FRF")
        extra = [o for o, v in (("MODEL", args.model), ("--pose", args.pose),
                                ("--axis", args.axis), ("--relative-to", args.relative_to),
                                ("--zeta", args.zeta))
                 if v]
        if extra:
            raise UsageError(f"--{'modal' if args.modal is not None else 'uff'} gives the "
                             f"tool alone, without a machine model: leave out "
                             f"{', '.join(extra)}")
        if args.uff is not None:
            if args.method == "sdm":
                raise UsageError("--method sdm needs modes; a measured FRF (--uff) takes the "
                                 "zero-order method (--method zoa), or fit modes and give "
                                 "them with --modal")
            dynamics = read_uff58(args.uff, "--uff")
            info["source"] = {"uff": str(args.uff),
                              "lines": int(dynamics.frequency_hz.size)}
            title = f"measured FRF {os.path.basename(args.uff)}"
        else:
            dynamics = parse_modal(args.modal)
            _check_work(args.method, rpm.size, args.steps,
                        dominant_modes(dynamics, args.keep).frequency_hz.size,
                        "modes kept by --keep")
            info["source"] = {"modal": [{"frequency_hz": float(f), "damping_ratio": float(z),
                                         "shape_x": float(s[0]), "shape_y": float(s[1])}
                                        for f, z, s in zip(dynamics.frequency_hz,
                                                           dynamics.damping_ratio,
                                                           dynamics.shapes.T)]}
            title = "tool from modal parameters"
        lobes = compute_lobes(dynamics, milling, rpm, method=args.method,
                              steps_per_period=args.steps, keep=args.keep)
    else:
        model, _ = _model(args.model)
        at = _check_point(model, args.at, "--at")
        rel = None if args.relative_to is None else _check_point(model, args.relative_to,
                                                                  "--relative-to")
        if rel == at:
            raise UsageError("--relative-to must be another point than --at")
        damping = model_damping(model, args.zeta)
        options = LobeOptions(at, rel, args.modes, damping, args.method, args.steps,
                              args.keep)
        fixed = parse_pose(args.pose, model)
        info["source"] = {"model": model.name, "file": str(model.source), "point": at,
                          "relative_to": rel, "damping": damping_text(model, damping),
                          "modes": args.modes}
        rel_text = f" relative to {rel}" if rel else ""
        if args.axis:
            from .analysis.sweep import grid

            jobs = worker_count(args.jobs)
            axes = sweep_axes(args.axis, model)
            both = sorted(set(fixed) & set(axes))
            if both:
                raise UsageError(f"axis {both[0]!r} is given by --pose and by --axis; give "
                                 "it once")
            count = math.prod(v.size for v in axes.values())
            if count * rpm.size > MAX_MAP_VALUES:
                raise UsageError(f"--axis/--rpm: {count:,} poses x {rpm.size:,} speeds = "
                                 f"{count * rpm.size:,} depths, more than "
                                 f"{MAX_MAP_VALUES:,}, the limit of a map over poses; give "
                                 "fewer poses or speeds")
            # the modes kept at each pose are known only there: count all --modes
            _check_work(args.method, rpm.size, args.steps, args.modes, "--modes")
            poses = [fixed | p for p in grid(axes)]
            _check_poses(model, poses)
            lmap = lobes_map(model, poses, milling, rpm, options, jobs=jobs)
            title = f"{model.name}: {at}{rel_text}, {len(poses)} poses"
        else:
            from .placement import check_pose

            try:
                full = check_pose(model, fixed)
            except MachdynError as exc:
                raise UsageError(f"--pose: {exc}") from None
            structure = prepare(model)
            dyn = pose_dynamics(structure, full, milling, options)
            _check_work(args.method, rpm.size, args.steps,
                        dominant_modes(dyn, args.keep).frequency_hz.size,
                        "modes kept by --keep")
            lobes = compute_lobes(dyn, milling, rpm, method=args.method,
                                  steps_per_period=args.steps, keep=args.keep)
            info["source"]["pose"] = full
            title = f"{model.name}: {at}{rel_text}, {_pose_text(full, model)}"
    written = []
    if lmap is not None:
        info = lobes_map_json(lmap, info, depth)
        if args.out:
            written = write_out(args.out, lobes_map_files(lmap, info, title))
        if args.json:
            print(json.dumps(info))
            return 0
        _print_lobes_map(lmap, title, depth, model)
    else:
        info |= lobes.to_json()
        if args.out:
            written = write_out(args.out, lobes_files(lobes, info, title))
        if args.json:
            print(json.dumps(info))
            return 0
        _print_lobes(lobes, title, milling)
    if args.out:
        print(f"wrote {len(written)} files to {args.out}: {', '.join(written)}")
    return 0


def _check_poses(model, poses) -> None:
    from .placement import check_pose

    for p in poses:
        try:
            check_pose(model, p)
        except MachdynError as exc:
            raise UsageError(f"--axis/--pose: {exc}") from None


def _mm(depth_m: float, unit: str = "") -> str:
    """A depth in mm for a table whose column says mm (``unit=""``) or for a sentence
    (``unit=" mm"``); a speed without a boundary is "stable (no boundary)"."""
    return ("stable (no boundary)" if not math.isfinite(depth_m)
            else f"{depth_m * 1e3:.4g}{unit}")


def _process_text(m) -> str:
    return (f"{m.teeth} teeth, D = {m.diameter_m * 1e3:g} mm, a_e/D = {m.radial_immersion:g} "
            f"{'down' if m.down_milling else 'up'}-milling, Kt = {m.kt_N_per_m2:.3g} N/m², "
            f"Kn = {m.kn_N_per_m2:.3g} N/m²")


def _print_lobes(lobes, title: str, milling) -> None:
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    con = Console()
    what = "zero-order" if lobes.method == "zoa" else (
        f"semi-discretisation, {lobes.steps_per_period} steps, {lobes.modes} modes")
    con.print(escape(f"{title}; {_process_text(milling)}; {what}; "
                     f"{lobes.rpm[0]:g} ... {lobes.rpm[-1]:g} rpm ({lobes.rpm.size} speeds)"))
    d, r, hz = lobes.minimum
    t = Table("", "depth (mm)", "spindle speed (rpm)", "chatter (Hz)")
    t.add_row("minimum stable depth", _mm(d), f"{r:.0f}",
              "" if not math.isfinite(hz) else f"{hz:.1f}")
    for k, (s, a) in enumerate(lobes.best_speeds(), 1):
        t.add_row(f"best speed {k}", _mm(a), f"{s:.0f}", "")
    con.print(t)
    if lobes.method == "zoa":
        con.print(f"zero-order floor (lowest lobe minimum at any speed): "
                  f"{_mm(lobes.floor_m, ' mm')}")
    err = np.asarray(lobes.depth_error_m, float)
    ok = np.isfinite(err) & np.isfinite(lobes.depth_m) & (lobes.depth_m > 0)
    if ok.any():
        rel = np.where(ok, err / np.where(ok, lobes.depth_m, 1.0), np.nan)
        k = int(np.nanargmax(rel))
        con.print(f"estimated discretisation error of the boundary ({lobes.steps_per_period} "
                  f"steps a period against twice as many): at most {100 * rel[k]:+.1f} % "
                  f"({1e3 * err[k]:+.3g} mm at {lobes.rpm[k]:.0f} rpm; positive: the "
                  "boundary above is that much too deep; --steps raises the resolution)")
    if lobes.note:
        warn(lobes.note)


def _speed_ranges_text(ranges) -> str:
    """``"300-425 rpm; 1355 rpm"``: every range and every single speed with its unit."""
    return "; ".join(f"{a:.0f} rpm" if a == b else f"{a:.0f}-{b:.0f} rpm" for a, b in ranges)


def _print_lobes_map(lmap, title: str, depth: float | None, model) -> None:
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    con = Console()
    units = [lmap.axis_units.get(a) == "rad" for a in lmap.axes]
    t = Table(*[f"{a} ({'deg' if r else 'm'})" for a, r in zip(lmap.axes, units)],
              "minimum stable depth (mm)", "at (rpm)",
              title=escape(f"{title}: minimum stable depth per pose ({lmap.method})"))
    for p in range(lmap.poses.shape[0]):
        t.add_row(*[f"{np.degrees(v) if r else v:g}" for v, r in zip(lmap.poses[p], units)],
                  _mm(lmap.min_depth_m[p]), f"{lmap.min_depth_rpm[p]:.0f}")
    con.print(t)
    env = lmap.envelope_m
    i = int(np.argmin(env))
    where = _pose_text(lmap.pose(int(lmap.envelope_pose[i])), model)
    con.print(escape(f"worst case over the poses: {_mm(env[i], ' mm')} at "
                     f"{lmap.rpm[i]:.0f} rpm ({where})"))
    from .analysis.lobes_map import best_speeds

    con.print("best speeds of the worst case: " + "; ".join(
        f"{s:.0f} rpm ({_mm(a, ' mm')})" for s, a in best_speeds(lmap.rpm, env)))
    if depth is not None:
        ranges = lmap.speed_ranges(depth)
        con.print(f"stable at every pose at {depth * 1e3:g} mm: "
                  + (_speed_ranges_text(ranges) if ranges else "no speed of the grid"))


def _zeta_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--zeta", type=float,
                   help="modal damping ratio of every mode, in place of the model's modal "
                        "damping (default: the model's damping section, else 0.02)")


def _substructure_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--substructure", metavar="BODIES",
                   help="condense these bodies (names or patterns, comma-separated, e.g. "
                        "'bed,column_*'), which no axis may move, once into one modal body "
                        "before the analysis (docs/substructuring.md)")
    p.add_argument("--substructure-modes", type=int, default=20, metavar="N",
                   help="fixed-interface modes the condensed body keeps besides its inertia "
                        "corrections (default 20)")


def condensed(model, args):
    """``model`` with ``--substructure``'s bodies condensed (unchanged without it); what was
    condensed goes to stderr."""
    if not getattr(args, "substructure", None):
        return model
    from .errors import ModelError
    from .substructure import select, substructure

    if args.substructure_modes < 0:
        raise UsageError(f"--substructure-modes must be >= 0, got {args.substructure_modes}")
    try:
        chosen = select(model, [t.strip() for t in args.substructure.split(",")])
    except ModelError as exc:
        raise UsageError(f"--substructure: {exc.message}") from None
    sub = substructure(model, chosen, n_modes=args.substructure_modes)
    modes = (f"{args.substructure_modes} fixed-interface modes to "
             f"{sub.highest_mode_hz:.0f} Hz and " if args.substructure_modes else "")
    bodies = f"{len(chosen)} " + ("body" if len(chosen) == 1 else "bodies")
    warn(f"substructure: {bodies} ({sub.n_dof_full} DOF) condensed into one "
         f"modal body: {len(sub.interface_nodes)} interface nodes, {sub.n_modes} generalised "
         f"coordinates ({modes}the interior's inertia corrections)")
    return sub.model


def _operating_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--stiffness", choices=["load", "ideal"], default="load",
                   help="joints linearised at the operating point under gravity and process "
                        "force (load, default) or taken at zero load (ideal)")
    p.add_argument("--force", metavar="FX,FY,FZ", help="static process force at the point "
                                                        "--at (N), e.g. 0,0,-2000")
    p.add_argument("--at", default="tcp", help="point of the process force (default tcp)")
    p.add_argument("--gravity", metavar="GX,GY,GZ",
                   help="gravity (m/s^2) instead of the model's, e.g. 0,0,-9.81 or 0,0,0")


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="machdyn",
        description="Statics and dynamics of machine tools at every pose of their axes. "
                    "Without MODEL, commands use the built-in gantry example.")
    sub = p.add_subparsers(dest="command", required=True)
    _command(sub, "check", "validate a model and summarise it", cmd_check, pose=False)
    m = _command(sub, "modes", "natural frequencies and mode labels at a pose", cmd_modes)
    m.add_argument("--n", type=int, default=10, help="number of modes (default 10)")
    m.add_argument("--damped", action="store_true",
                   help="also the complex (damped) modes: damped and undamped natural "
                        "frequency and damping ratio of each, from the model's damping")
    m.add_argument("--zeta", type=float,
                   help="with --damped: modal damping ratio of every mode, in place of the "
                        "model's modal damping")
    _operating_options(m)
    _substructure_options(m)
    st = _command(sub, "static", "static stiffness and deflection at a point, absolute or "
                                 "relative to another point", cmd_static)
    st.add_argument("--at", default="tcp", help="the point (default tcp)")
    st.add_argument("--relative-to", dest="relative_to", metavar="POINT",
                    help="a second point (the workpiece, the table): compliance of the "
                         "relative motion under equal and opposite forces")
    st.add_argument("--force", metavar="FX,FY,FZ",
                    help="a force (N) on --at (and the opposite one on --relative-to): the "
                         "deflection it gives")
    st.add_argument("--stiffness", choices=["load", "ideal"], default="load",
                    help="joints at the operating point under gravity (load, default) or at "
                         "zero load (ideal)")
    st.add_argument("--gravity", metavar="GX,GY,GZ", help="gravity (m/s^2) instead of the "
                                                          "model's")
    f = _command(sub, "frf", "frequency response (receptance) at a point, direct and "
                             "cross, absolute or relative", cmd_frf)
    f.add_argument("--at", default="tcp", help="the point of the force (default tcp)")
    f.add_argument("--dir", default="x,y,z", help="directions of force and response, of x, "
                                                  "y, z, rx, ry, rz (default x,y,z)")
    f.add_argument("--response-at", dest="response_at", metavar="POINT",
                   help="the response point (default: --at)")
    f.add_argument("--relative-to", dest="relative_to", metavar="POINT",
                   help="a second point: responses relative to it, forces equal and "
                        "opposite on it (tool against workpiece)")
    f.add_argument("--fmax", type=float, default=512.0, help="highest frequency (Hz), "
                                                              "default 512, at most 1e6")
    f.add_argument("--lines", type=int, default=1024, help="spectral lines (default 1024)")
    _zeta_option(f)
    f.add_argument("--modes", type=int, default=40,
                   help="modes in the superposition (default 40; the rest by the residual)")
    f.add_argument("--method", choices=["modal", "direct"], default="modal",
                   help="modal superposition (default) or a direct solution at each line "
                        "(also chosen where joints have dampers or modal bodies their own "
                        "damping)")
    f.add_argument("--stiffness", choices=["load", "ideal"], default="load",
                   help="joints at the operating point (load, default) or at zero load")
    f.add_argument("--out", metavar="DIR", help="write frf.csv, frf.json, frf.png and "
                                                "frf.uff (UFF 58) to DIR")
    w = _command(sub, "sweep", "operating point and modes over many poses, modes tracked "
                               "by MAC (--pose holds the axes not swept)", cmd_sweep,
                 model_help="model file (YAML); default: built-in gantry over X = -0.4..0.4 m")
    w.add_argument("--axis", action="append", metavar="AXIS=START:STOP:COUNT",
                   help="positions of one axis (m), a range or a list X=-0.4,0,0.4; repeat "
                        "for a grid")
    w.add_argument("--n", type=int, default=8, help="number of modes to track (default 8)")
    _operating_options(w)
    w.add_argument("--point", metavar="POINT",
                   help="map this point's static stiffness and minimum dynamic stiffness "
                        "(N/µm, x, y, z) over the poses, e.g. --point tcp")
    w.add_argument("--zeta", type=float,
                   help="modal damping ratio of the dynamic stiffness, in place of the "
                        "model's modal damping (default: the model's, else 0.02)")
    _substructure_options(w)
    w.add_argument("--basis", choices=("exact", "auto", "reduced"), default="exact",
                   help="how the modes are solved: exact (default) at every pose; reduced: "
                        "from a certified reduced basis, every frequency with a guaranteed "
                        "bound on its error, exact where a bound exceeds --basis-tol; auto: "
                        "reduced where that is faster (a Ritz subspace of at most half the "
                        "model that certifies its training poses), else exact")
    w.add_argument("--basis-tol", type=float, default=1e-6, metavar="TOL",
                   help="largest relative frequency error the reduced basis may have "
                        "(default 1e-6)")
    w.add_argument("--jobs", type=int, default=1, help="worker processes (default 1)")
    w.add_argument("--dask", metavar="ADDRESS",
                   help="run the poses on a dask.distributed scheduler (tcp://host:8786), or "
                        "local:N for a local cluster of N processes")
    w.add_argument("--out", metavar="DIR", help="write CSV, JSON and PNG plots to DIR")
    r = _command(sub, "report", "one self-contained HTML page: model summary, warnings, "
                                "modes with energy shares, animated 3D mode shapes and, "
                                "with --axis, the sweep's plots", cmd_report)
    r.add_argument("--axis", action="append", metavar="AXIS=START:STOP:COUNT",
                   help="sweep these positions too (as machdyn sweep); --pose holds the "
                        "other axes")
    r.add_argument("--n", type=int, default=8, help="number of modes (default 8)")
    _operating_options(r)
    r.add_argument("--jobs", type=int, default=1, help="worker processes of the sweep "
                                                       "(default 1)")
    r.add_argument("--out", metavar="DIR", help="write report.html into DIR (default: "
                                                "report.html in the current folder)")
    _simulate_options(_command(
        sub, "simulate", "a move of the axes in time (feed drives or prescribed motion): "
                         "overshoot, settling, tracking error at a point (--pose holds the "
                         "axes that do not move)", cmd_simulate))
    s = _command(sub, "statespace", "the plant at a pose as a state-space model (drive "
                                    "forces and a force at a point -> encoders, scales and "
                                    "the point's motion), saved as .npz", cmd_statespace)
    s.add_argument("--at", metavar="POINT",
                   help="the point of the force inputs and motion outputs (default tcp if "
                        "the model has one; none: drives only)")
    s.add_argument("--basis", choices=["modes", "full"], default="modes",
                   help="coordinates: modes and the inputs' static responses (default), or "
                        "every DOF of the system")
    s.add_argument("--modes", type=int, default=30,
                   help="modes in the basis (default 30)")
    _zeta_option(s)
    s.add_argument("--prescribed", action="store_true",
                   help="leave out the model's drives (no drive inputs or encoders; their "
                        "motor joints keep their stiffness)")
    s.add_argument("--out", metavar="FILE.npz", required=True,
                   help="the .npz file to write (A, B, C, D, inputs, outputs, their units, "
                        "the pose)")
    _lobes_options(_command(
        sub, "lobes", "milling stability lobes (limiting depth of cut against spindle "
                      "speed) at a pose, over poses (--axis) or of a tool alone (--modal, "
                      "--uff)", cmd_lobes))
    return p


#: a negative number, also with an exponent (-6e8): a value, not an option, for ``lobes``
#: (argparse's own pattern has no exponent, so ``--kt -6e8`` ended in "expected one
#: argument" and the whole usage instead of the range of kt)
_NEGATIVE_NUMBER = re.compile(r"^-(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?$")


def _lobes_options(p: argparse.ArgumentParser) -> None:
    # lobes has no option that looks like a negative number, so such words are values
    p._negative_number_matcher = _NEGATIVE_NUMBER
    p.add_argument("--at", default="tcp", help="the tool point (default tcp)")
    p.add_argument("--relative-to", dest="relative_to", metavar="POINT",
                   help="the workpiece point: lobes of the relative tool-workpiece motion "
                        "(default: the tool alone)")
    p.add_argument("--process", metavar="FILE.yaml",
                   help="the cut as YAML: teeth, diameter, kt, kn, immersion, milling "
                        "(up/down), optional feed, tool_axis, rpm (docs/chatter.md)")
    p.add_argument("--teeth", help=f"number of teeth, 1 ... {MAX_TEETH}")
    p.add_argument("--diameter", help="tool diameter (m, or e.g. 10mm)")
    p.add_argument("--kt", help="tangential cutting force coefficient (N/m^2)")
    p.add_argument("--kn", help="normal (radial) cutting force coefficient (N/m^2)")
    p.add_argument("--immersion", help="radial immersion a_e/D in (0, 1] (1: a slot)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--up", action="store_true", help="up-milling (conventional)")
    g.add_argument("--down", action="store_true", help="down-milling (climb)")
    p.add_argument("--feed", metavar="FX,FY,FZ",
                   help="feed direction in the machine frame (default 1,0,0)")
    p.add_argument("--rpm", metavar="START:STOP:COUNT",
                   help="spindle speeds (rpm), a range or a list (default 5000:25000:401)")
    p.add_argument("--method", choices=["zoa", "sdm"], default="zoa",
                   help="zero-order (Altintas-Budak, default) or semi-discretisation "
                        "(Insperger-Stepan; finds the flip lobes of low immersion)")
    p.add_argument("--steps", type=int, default=40,
                   help="semi-discretisation steps per tooth period (default 40)")
    p.add_argument("--keep", type=float, default=0.02,
                   help="semi-discretisation: keep the modes whose resonant peak is at "
                        "least this fraction of the largest (default 0.02; 0: all)")
    p.add_argument("--modes", type=int, default=30,
                   help="modes of the machine model (default 30)")
    p.add_argument("--modal", metavar="F_HZ,ZETA,K_N_PER_M[;...]",
                   help="a tool without a machine model: modes (Hz, damping ratio, N/m), "
                        "each along x (x:...), y (y:...) or, unprefixed, one along each")
    p.add_argument("--uff", metavar="FILE",
                   help="a measured tool point: the xx, xy, yx, yy FRFs of a UFF 58 file "
                        "(zero-order method)")
    _zeta_option(p)
    p.add_argument("--axis", action="append", metavar="AXIS=START:STOP:COUNT",
                   help="lobes over the poses of this axis (m), e.g. X=-0.4:0.4:41; repeat "
                        "for a grid: lobes_map.csv, envelope.csv, envelope.png, "
                        "min_depth.png")
    p.add_argument("--depth", metavar="DEPTH",
                   help="with --axis: the spindle speeds stable at every pose at this axial "
                        "depth (m, or e.g. 2mm)")
    p.add_argument("--jobs", type=int, default=1,
                   help="with --axis: worker processes (default 1)")
    p.add_argument("--out", metavar="DIR",
                   help="write lobes.csv, lobes.json and lobes.png (with --axis the map's "
                        "files) to DIR")


def _simulate_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--move", action="append", metavar="AXIS=START:STOP",
                   help="a point-to-point move of one axis (m; rotary: rad or e.g. "
                        "0:90deg); repeat for several axes, which start and end together")
    p.add_argument("--t", metavar="T0[:T1]",
                   help="start (and end) of the move (s). A ramp needs T0:T1. A trapezoid or "
                        "S-curve with --v/--a(/--j) is time-optimal from T0; without limits "
                        "it ends at T1: a trapezoid accelerates for the first third of the "
                        "time, cruises a third and brakes the last third; an S-curve also "
                        "(t_acc = T/3), each acceleration phase rising, constant and falling "
                        "for a third of it (t_jerk = T/9)")
    p.add_argument("--profile", choices=["ramp", "trapezoid", "scurve"],
                   help="shape of the move (default trapezoid)")
    p.add_argument("--v", type=float, help="velocity limit (m/s; rotary axes rad/s)")
    p.add_argument("--a", type=float, help="acceleration limit (m/s^2; rotary rad/s^2)")
    p.add_argument("--j", type=float, help="jerk limit of an S-curve (m/s^3; rotary rad/s^3)")
    p.add_argument("--waypoints", metavar="FILE.csv",
                   help="the motion from timed waypoints instead of --move: columns t_s, "
                        "then <axis>_m, <axis>_deg or <axis>_rad (a clamped cubic spline)")
    p.add_argument("--duration", type=float,
                   help=f"length of the run from t = 0 (s; default: the move's end + "
                        f"{SETTLE_TIME:g} s)")
    p.add_argument("--dt", type=float, default=1e-4, help="time step (s, default 1e-4)")
    p.add_argument("--every", type=int, metavar="N",
                   help="write every N-th step to timeseries.csv and the plots (default: at "
                        "most about 20,000 rows); the summary uses every step")
    p.add_argument("--point", metavar="POINT",
                   help="the point summarised and written (default tcp, else the model's "
                        "first point)")
    p.add_argument("--tolerance", type=float, default=1e-6,
                   help="settling band about the final value (m, default 1e-6)")
    _zeta_option(p)
    p.add_argument("--modes", type=int, default=12,
                   help="modes per sampled pose in the reduction basis (default 12)")
    p.add_argument("--prescribed", action="store_true",
                   help="ignore the model's drives: every axis follows its profile ideally "
                        "(through its motor joint's stiffness)")
    p.add_argument("--out", metavar="DIR",
                   help="write timeseries.csv, summary.json, tracking.png and "
                        "tracking_error.png to DIR")


def _command(sub, name: str, text: str, func, pose: bool = True,
             model_help: str = "model file (YAML); default: built-in gantry"):
    """A subcommand with what every command takes: MODEL, --json (and --pose)."""
    p = sub.add_parser(name, help=text)
    p.add_argument("model", nargs="?", help=model_help)
    if pose:
        p.add_argument("--pose", action="append",
                       help="axis positions in metres (rotary axes: rad, or with deg), e.g. "
                            "X=0.2,Z=-0.1 or B=30deg; may be repeated")
    p.add_argument("--json", action="store_true", help="print JSON to stdout")
    p.set_defaults(func=func)
    return p


def _exit_without_collecting() -> None:
    """Spare the interpreter's exit the garbage collections over every object alive (about
    40 ms of a 300 ms ``machdyn check``, most of them numpy's, pydantic's and rich's module
    state, which the process frees on exit anyway): those objects move to the collector's
    permanent generation (:func:`gc.freeze`), which exit does not scan. Nothing is skipped
    that exit guarantees: Python promises no finalizer (``__del__``) of an object that still
    exists at exit; standard output is flushed and atexit handlers run as before. Only for
    the process's own command line, never for a caller of :func:`main` in a longer-lived
    process, whose objects must stay collectable."""
    import gc

    gc.freeze()


def main(argv: list[str] | None = None) -> int:
    """Run one command; exit code 0, 2 for invalid input (MachdynError), 130 on Ctrl-C."""
    try:
        args = _parser().parse_args(argv)
        from .threads import blas_threads_small

        # one BLAS thread: machdyn's dense systems are small (threads only cost time below
        # about a thousand DOF) and its large ones go to SuperLU and ARPACK, which do not
        # use BLAS threads; parallelism is across poses (--jobs)
        with blas_threads_small():
            code = args.func(args)
        if argv is None:  # the process's own command line (machdyn, python -m machdyn)
            _exit_without_collecting()
        return code
    except MachdynError as exc:
        print(f"machdyn: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("machdyn: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader went away (| head): stop quietly
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
