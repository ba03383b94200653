"""Small model builders shared by the tests (plain functions, no fixtures)."""

import importlib.util
import math
import textwrap
from pathlib import Path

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


def craig_bampton(k, m, boundary, n_modes):
    """Dense Craig–Bampton reduction (written here, independent of machdyn.fe): the
    ``boundary`` DOF first, then ``n_modes`` mass-normalised fixed-interface modes.
    Returns ``(K_r, M_r)``."""
    import scipy.linalg as la

    k, m = np.asarray(k, float), np.asarray(m, float)
    n = k.shape[0]
    b = np.asarray(boundary)
    i = np.setdiff1d(np.arange(n), b)
    psi = -np.linalg.solve(k[np.ix_(i, i)], k[np.ix_(i, b)])
    lam, phi = la.eigh(k[np.ix_(i, i)], m[np.ix_(i, i)])
    # keep a cluster of repeated modes whole, as machdyn does: a cut through it would keep
    # a subspace that changes with round-off (the BLAS kernel)
    while n_modes < lam.size and lam[n_modes] - lam[n_modes - 1] <= 1e-6 * lam[n_modes - 1]:
        n_modes += 1
    lam, phi = lam[:n_modes], phi[:, :n_modes]
    t = np.zeros((n, b.size + n_modes))
    t[b, np.arange(b.size)] = 1.0
    t[np.ix_(i, np.arange(b.size))] = psi
    t[np.ix_(i, b.size + np.arange(n_modes))] = phi
    return t.T @ k @ t, t.T @ m @ t


def modal_beam(name="col", length=1.0, n=40, every=4, n_modes=12, section=None,
               start=(0, 0, 0), direction=(1, 0, 0)):
    """A machdyn beam reduced by Craig–Bampton to every ``every``-th node (6 DOF each) and
    ``n_modes`` modes, as a ModalBody with the node set ``rail`` (all interface nodes)."""
    from machdyn.model.core import ModalBody
    from machdyn.reduced import ReducedBody

    b = beam(name, length, n, section or slender_section(0.05, 0.03), start=start,
             direction=direction)
    st = machdyn.prepare(machdyn.Model(bodies=(b,)), dense=True)
    nodes_i = np.arange(0, n + 1, every)
    bdofs = np.concatenate([np.arange(6 * k, 6 * k + 6) for k in nodes_i])
    kr, mr = craig_bampton(st.K, st.M, bdofs, n_modes)
    n_modes = kr.shape[0] - bdofs.size  # a cluster at the cut is kept whole
    x = st.parts[name].nodes[nodes_i]
    sec = b.section
    rho = b.material.density
    inertia_axial = rho * (sec.Iy + sec.Iz) * length
    e = np.asarray(direction, float) / np.linalg.norm(direction)
    # inertia of a slender bar about its centre: m L^2/12 across plus the section's own
    i_t = b.mass * length**2 / 12
    inertia = (i_t + rho * sec.Iy * length) * np.eye(3)
    inertia += (inertia_axial - (i_t + rho * sec.Iy * length)) * np.outer(e, e)
    if abs(sec.Iy - sec.Iz) > 0:  # exact tensor from the beam's own mass matrix instead
        r = st.parts[name].rigid_basis()
        inertia = (r.T @ st.M @ r)[3:, 3:]
    body = ReducedBody(x, tuple(int(k) for k in nodes_i), 6, n_modes, kr, mr, b.mass,
                       st.parts[name].centre.copy(), inertia,
                       node_sets={"rail": tuple(range(len(nodes_i)))}, source="test")
    return ModalBody(name, body), b


def example_script(name: str):
    """The module of ``examples/<name>.py`` (the study scripts are not a package)."""
    path = Path(__file__).parents[1] / "examples" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
