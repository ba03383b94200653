"""machdyn: position-dependent statics and dynamics of machine tools.

The data flow is a chain of functions over plain data::

    model = machdyn.load("machine.yaml")        # or build machdyn.Model(...) in Python
    structure = machdyn.prepare(model)           # DOF map + bodies' matrices (pose-independent)
    placement = machdyn.place(structure, {"X": 0.2})
    system = machdyn.assemble(structure, placement)       # joints at zero load, or
    system = machdyn.system_at(structure, placement)      # at the operating point
    result = machdyn.modal(system, n=10)
    sweep = machdyn.sweep(model, machdyn.grid({"X": [-0.4, 0, 0.4]}))
"""

from importlib import import_module

from .errors import ConvergenceError, MachdynError, MechanismError, ModelError, PoseError
from .examples import example_path

#: Where each public name lives. They are imported on first use (PEP 562), so that
#: ``import machdyn`` and ``machdyn --help`` do not pay for scipy, pydantic and the
#: analyses a command does not use.
_LAZY = {
    "ModalResult": "analysis.modal", "modal": "analysis.modal",
    "Stiffness": "analysis.operating", "linearised": "analysis.operating",
    "operating_point": "analysis.operating", "system_at": "analysis.operating",
    "compliance": "analysis.static", "static": "analysis.static",
    "SweepResult": "analysis.sweep", "grid": "analysis.sweep", "sweep": "analysis.sweep",
    **{n: "model.core" for n in (
        "Axis", "AxisKind", "BallScrewJoint", "BeamBody", "BeamTheory", "Carriage",
        "FixedJoint", "Ground", "LinearGuide", "LinearMotor", "Model", "Point", "RigidBody",
        "RotaryBearing", "SpringJoint")},
    "load": "model.loader", "loads": "model.loader",
    "place": "placement", "prepare": "preparation", "assemble": "system",
}


def __getattr__(name: str):
    where = _LAZY.get(name)
    if where is None:
        raise AttributeError(f"module 'machdyn' has no attribute {name!r}")
    value = getattr(import_module(f".{where}", __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_LAZY))


__version__ = "0.1.0"

__all__ = [
    "Stiffness", "SweepResult", "compliance", "grid", "linearised", "operating_point",
    "static", "sweep", "system_at",
    "Axis", "AxisKind", "BallScrewJoint", "BeamBody", "BeamTheory", "Carriage",
    "ConvergenceError", "FixedJoint", "Ground", "LinearGuide", "LinearMotor", "MachdynError",
    "MechanismError", "ModalResult", "Model", "ModelError", "Point", "PoseError", "RigidBody",
    "RotaryBearing", "SpringJoint", "assemble", "example_path", "load", "loads", "modal",
    "modes_at", "place", "prepare",
]


def modes_at(model, pose: dict[str, float] | None = None, n: int = 10, stiffness=None):
    """Modal analysis of ``model`` at ``pose`` in one call.

    Load-dependent joints are linearised at the operating point under the model's gravity
    (``Stiffness.LOAD``) or taken at zero load (``Stiffness.IDEAL``).
    """
    from .analysis.modal import modal
    from .analysis.operating import Stiffness, system_at
    from .placement import place
    from .preparation import prepare

    structure = prepare(model)
    stiffness = Stiffness.LOAD if stiffness is None else stiffness
    return modal(system_at(structure, place(structure, pose), stiffness), n=n)
