"""Small model builders shared by the tests (plain functions, no fixtures)."""

import math
import textwrap

import numpy as np
from scipy.optimize import brentq

import machdyn
from machdyn.sections import from_properties, material

STEEL = material(210.0e9, 7850.0, nu=0.3)


def slender_section(b=0.010, h=0.006):
    """A thin rectangle given by properties (J chosen round for clean closed forms)."""
    return from_properties(A=b * h, Iy=b * h**3 / 12, Iz=h * b**3 / 12, J=2.0e-10)


def beam(name="beam", length=2.0, n=40, section=None, start=(0, 0, 0), direction=(1, 0, 0),
         theory=machdyn.BeamTheory.EULER_BERNOULLI, mat=STEEL, orientation=(0, 0, 1)):
    start = np.asarray(start, float)
    end = start + length * np.asarray(direction, float) / np.linalg.norm(direction)
    return machdyn.BeamBody(name, tuple(start), tuple(end), section or slender_section(), mat,
                            orientation=orientation, elements=n, theory=theory)


def block(name, mass, com, inertia=None):
    i = inertia if inertia is not None else mass * 0.01
    return machdyn.RigidBody(name, mass, tuple(com), ((i, 0, 0), (0, i, 0), (0, 0, i)))


def cantilever(length=2.0, n=40, section=None, **kw):
    return machdyn.Model(bodies=(beam(length=length, n=n, section=section, **kw),),
                         joints=(machdyn.FixedJoint("clamp", "ground", "beam", (0, 0, 0)),))


def free_free(length=2.0, n=40, section=None, **kw):
    return machdyn.Model(bodies=(beam(length=length, n=n, section=section, **kw),))


def four_row_normal(load: float, kh: float, n_balls: int, alpha: float, q0: float):
    """Closed form of a preloaded four-row carriage under a pure normal load (compression
    positive), both row groups in contact: the upper balls approach by a0 + s sin(a), the
    lower by a0 - s sin(a) (a0 = kh q0^(2/3)), Q(a) = (a/kh)^(3/2), and
    load = (N/2) sin(a) [Q_up - Q_low], K_nn = (N/2) sin^2(a) (k_up + k_low) with
    k = (3/2) Q^(1/3)/kh. Returns K_nn (N/m)."""
    a0 = kh * q0 ** (2 / 3)
    sa = math.sin(alpha)

    def force(s):
        return n_balls / 2 * sa * (((a0 + s * sa) / kh) ** 1.5
                                   - (max(a0 - s * sa, 0.0) / kh) ** 1.5) - load

    s = brentq(force, 0.0, a0 / sa, xtol=1e-16, rtol=1e-14)
    q_up, q_low = ((a0 + s * sa) / kh) ** 1.5, ((a0 - s * sa) / kh) ** 1.5
    return n_balls / 2 * sa**2 * 1.5 * (np.cbrt(q_up) + np.cbrt(q_low)) / kh


#: A small valid model file: a clamped beam with a block at its tip.
GOOD_MODEL = textwrap.dedent("""\
    machdyn: 1
    materials:
      steel: {E: 210.0e9, nu: 0.3, density: 7850}
    sections:
      bar: {type: rectangle, width: 0.05, height: 0.03}
    bodies:
      beam:
        type: beam
        start: [0, 0, 0]
        end: [1, 0, 0]
        section: bar
        material: steel
        elements: 4
      block:
        type: rigid
        mass: 10
        com: [1, 0, 0]
        inertia: [0.1, 0.1, 0.1]
    joints:
      - {name: clamp, type: fixed, bodies: [ground, beam], at: [0, 0, 0]}
      - {name: tip, type: fixed, bodies: [beam, block], at: [1, 0, 0]}
    """)
