"""Damping: the model (a small frozen strategy object), the damping matrix and complex modes.

A :class:`Damping` combines three independent parts, each optional:

- **modal damping ratios**: ``zeta`` (one global ratio), ratios that belong to physical
  modes (``modes``: :class:`~machdyn.model.damping.ModeRatio`, by label, frequency band or
  a reference mode at a reference pose; :func:`mode_ratios` finds them at each pose) and
  ``per_mode`` (ratios by rank: the first elastic modes in ascending frequency at each
  pose). In a modal superposition mode ``r`` gets the modal damping ``2 zeta_r omega_r``;
  as a matrix (direct solution, complex modes) it is
  ``C_modal = M_r Phi_r diag(2 zeta_r omega_r) Phi_r' M_r`` over the computed modes (modes
  not computed are then undamped by this part);
- **Rayleigh damping** ``C = alpha M + beta K`` (``alpha`` 1/s, ``beta`` s), or from two
  frequencies and ratios (:meth:`Damping.rayleigh_from`) by
  ``zeta_i = alpha / (2 omega_i) + beta omega_i / 2``;
- **discrete dampers in joints**: a 6-vector of joint-frame damping coefficients per
  connection (N s/m and N m s/rad, ordered as the joint's relative motion), assembled like
  joint stiffness, ``B' C_j B`` over the connection's DOF. A connection takes the vector
  given for its own name, else for its joint's name, else (``law_damping=True``) the
  ``damping`` of its law (a spring's :class:`~machdyn.joints.linear.LinearLaw`).

Rayleigh and modal damping are proportional (the undamped modes stay the modes); joint
dampers in general are not: the complex modes of :func:`complex_modes` then give damped
frequencies and damping ratios.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import scipy.linalg as la
import scipy.sparse as sp

from ..errors import MachdynError
from ..kinematics import rotate_dofs
from ..labels import label_modes
from ..model.core import field_path
from ..model.damping import NONE, Damping, ModeRatio  # noqa: F401  (re-exported)
from ..system import System, add_triplets
from ..units import pose_text

#: Largest reduced DOF count for the dense state-space eigenproblem (2n x 2n).
COMPLEX_MODES_MAX_DOF = 3000
#: Eigenvalues (omega^2) closer than this (relative, chained) are one cluster of repeated
#: modes: their shapes are any basis of one subspace (different on every BLAS kernel), so
#: ratios given by mode are averaged over the cluster (as in fe.craig_bampton.CLUSTER).
CLUSTER = 1e-6


def _joint_triplets(system: System, damping: Damping):
    rows, cols, vals = [], [], []
    for c in system.placement.connections:
        d = damping.joint_coefficients(c) if c.dofs.size else None
        if d is None:
            continue
        r, cc = c.block_index
        rows.append(r), cols.append(cc)
        vals.append((c.B.T @ (d[:, None] * c.B)).ravel())
    if not rows:
        e = np.zeros(0, dtype=int)
        return e, e, np.zeros(0)
    return np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)


def body_modal_damping(reduced, start: int):
    """Triplets of a modal body's own damping: the ratios ``modal_damping`` of its
    fixed-interface modes (a reduced body's data), on its modal coordinates. Where the
    modal block is diagonal (the coordinates are the fixed-interface modes, as in a
    Craig–Bampton body) ratio ``i`` belongs to coordinate ``i``:
    ``C_ii = 2 zeta_i sqrt(K_ii M_ii)``. Otherwise, with the block's eigenvectors ``Psi``
    (``K_mm Psi = M_mm Psi W^2``, ``Psi' M_mm Psi = I``, ascending),
    ``C_mm = M_mm Psi diag(2 zeta_i w_i) Psi' M_mm``. Either way each fixed-interface mode
    gets exactly its ratio."""
    zeta = getattr(reduced, "modal_damping", None)
    nm = reduced.n_modes
    if zeta is None or nm == 0 or not np.any(zeta):
        e = np.zeros(0, dtype=int)
        return e, e, np.zeros(0)
    zeta = np.broadcast_to(np.asarray(zeta, float), (nm,))
    first = reduced.n_dof - nm
    k = np.asarray(reduced.K, float)[first:, first:]
    m = np.asarray(reduced.M, float)[first:, first:]
    if _diagonal(k) and _diagonal(m):
        # the coordinates are the modes (any order): ratio i on coordinate i
        block = np.diag(2 * zeta * np.sqrt(np.clip(np.diag(k) * np.diag(m), 0, None)))
    else:
        # coupled coordinates: the ratios go to the block's modes in ascending frequency
        w2, psi = la.eigh(k, m)
        mpsi = m @ psi
        block = (mpsi * (2 * zeta * np.sqrt(np.clip(w2, 0, None)))) @ mpsi.T
    idx = start + first + np.arange(nm)
    return np.repeat(idx, nm), np.tile(idx, nm), block.ravel()


def _diagonal(a: np.ndarray) -> bool:
    """Off-diagonal terms below 1e-9 of the geometric mean of their two diagonal terms
    (scale-free: each entry against its own row and column)."""
    d = np.sqrt(np.abs(np.diag(a)))
    off = np.abs(a - np.diag(np.diag(a)))
    return bool(np.all(off <= 1e-9 * np.outer(d, d)))


def _damped_bodies(system: System) -> list:
    """``(reduced body, first DOF)`` of each modal body with damping ratios of its own."""
    from ..bodies import ModalPart

    return [(p.reduced, p.start) for p in system.structure.parts.values()
            if isinstance(p, ModalPart) and p.reduced.n_modes
            and getattr(p.reduced, "modal_damping", None) is not None
            and np.any(p.reduced.modal_damping)]


def _body_triplets(system: System):
    found = [body_modal_damping(r, s) for r, s in _damped_bodies(system)]
    if not found:
        e = np.zeros(0, dtype=int)
        return e, e, np.zeros(0)
    return tuple(np.concatenate(x) for x in zip(*found))


def has_body_damping(system: System) -> bool:
    """Whether a modal body of ``system`` brings damping ratios of its own."""
    return bool(_damped_bodies(system))


def damping_matrix(system: System, damping: Damping) -> np.ndarray | sp.csr_matrix:
    """The viscous damping matrix ``alpha M + beta K + sum B' C_j B`` plus the modal bodies'
    own damping (:func:`body_modal_damping`) over the full DOF space (N s/m; dense or CSR
    like ``system.K``). The modal part is not in it (it needs modes: see
    :func:`modal_damping_matrix`)."""
    base = damping.alpha * system.M + damping.beta * system.K
    if not sp.issparse(base):
        base = np.asarray(base, dtype=float)
    else:
        base = sp.csr_matrix(base)
    joints = _joint_triplets(system, damping)
    bodies = _body_triplets(system)
    return add_triplets(base, *(np.concatenate([a, b]) for a, b in zip(joints, bodies)))


def reduce(system: System, c_full):
    """``T' C T`` (``C`` when there are no rigid joints)."""
    if system.T is None:
        return c_full
    t = system.T
    return t.T @ c_full @ t


# ---------------------------------------------------------------- ratios by mode
def resolve(structure, damping: Damping) -> Damping:
    """``damping`` with the shape of every reference mode (:class:`ModeRatio` with
    ``pose`` and ``mode``) computed for ``structure``: elastic mode ``mode`` at its pose,
    the system linearised at the operating point under the model's gravity (as
    ``machdyn modes --pose`` gives it), mass-normalised and turned into the machine frame.
    Do it once before many poses (a sweep, a map); :func:`mode_ratios` does it itself
    where it is not done. Entries already resolved for this structure are kept."""
    from ..placement import place
    from .modal import modal
    from .operating import Stiffness, system_at

    todo = [m for m in damping.modes if m.mode is not None and not _resolved(m, structure)]
    if not todo:
        return damping
    found = {}
    for pose in dict.fromkeys(m.pose for m in todo):
        want = max(m.mode for m in todo if m.pose == pose)
        where = ", ".join(f"{k} = {v:g}" for k, v in pose) or "the home pose"
        try:
            placement = place(structure, dict(pose))
            system = system_at(structure, placement, Stiffness.LOAD)
            k = want
            while True:  # as many elastic modes as asked, above the free motions
                res = modal(system, n=k, label=False, check=False)
                n_rigid = int(np.count_nonzero(res.rigid))
                if k - n_rigid >= want or res.frequency_hz.size < k:
                    break
                k = want + n_rigid
        except MachdynError as exc:
            first = next(m for m in todo if m.pose == pose)
            raise MachdynError(f"{_entry(structure.model, damping, first)}: the reference "
                               f"pose {where}: {exc}") from None
        el = ~res.rigid
        if int(el.sum()) < want:
            last = next(m for m in todo if m.pose == pose and m.mode == want)
            raise MachdynError(f"{_entry(structure.model, damping, last)}: reference mode "
                               f"{want} at {where}: the machine has only {int(el.sum())} "
                               "elastic modes there")
        shapes = rotate_dofs(placement.rotations, res.shapes[:, el][:, :want])
        found[pose] = (shapes, res.frequency_hz[el][:want])
    modes = tuple(dataclasses.replace(m, shape=found[m.pose][0][:, m.mode - 1],
                                      frequency_hz=float(found[m.pose][1][m.mode - 1]))
                  if m in todo else m for m in damping.modes)
    return dataclasses.replace(damping, modes=modes)


def _entry(model, damping: Damping, m: ModeRatio) -> str:
    """``file:line: damping.modes[i]`` of an entry (the line where the model file has it)."""
    from ..model.loader import line_of  # only for this message: the loader is heavy

    path = ("damping", "modes", damping.modes.index(m))
    line = line_of(model.lines, path) if getattr(model, "lines", None) else None
    source = getattr(model, "source", "<python>")
    return f"{source}:{line}: {field_path(path)}" if line else \
        f"{source}: {field_path(path)}"


def _resolved(m: ModeRatio, structure) -> bool:
    return m.shape is not None and m.shape.shape == (structure.n_dof,)


def _mac(a: np.ndarray, b: np.ndarray, m) -> np.ndarray:
    """Mass-weighted MAC between the columns of ``a`` (n, k) and ``b`` (n, l)."""
    ab = a.T @ np.asarray(m @ b)
    aa = np.einsum("ij,ij->j", a, np.asarray(m @ a))
    bb = np.einsum("ij,ij->j", b, np.asarray(m @ b))
    with np.errstate(divide="ignore", invalid="ignore"):
        out = ab**2 / np.outer(aa, bb)
    return np.nan_to_num(out, nan=0.0, posinf=0.0)


def _clusters(omega2: np.ndarray) -> list[np.ndarray]:
    """Index groups of (nearly) repeated eigenvalues of ascending ``omega2``
    (:data:`CLUSTER`)."""
    groups, start = [], 0
    for i in range(1, omega2.size + 1):
        if i == omega2.size or omega2[i] - omega2[i - 1] > CLUSTER * abs(omega2[i - 1]):
            groups.append(np.arange(start, i))
            start = i
    return groups


def _identified(s: np.ndarray) -> np.ndarray:
    """Weight of the reference ratios in a mode whose MACs to the reference modes sum to
    ``s``: ``t^2 (3 - 2 t)`` with ``t = min(1, 2 s)``, 1 from ``s = 1/2`` on (a reference
    mode has a MAC above 1/2 with at most one mode of a pose, so there the mode is
    identified and takes the reference ratios whole), 0 at ``s = 0``, continuous with its
    slope in between."""
    t = np.clip(2.0 * s, 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def mode_ratios(system: System, damping: Damping, frequency_hz, shapes,
                labels=None) -> np.ndarray:
    """The modal damping ratio (k,) of each of ``k`` elastic modes of ``system``
    (``frequency_hz`` (k,) ascending, undamped; ``shapes`` (n_dof, k) over the full DOF
    space, any normalisation; ``labels`` their labels, computed here where a label rule
    needs them and none are given).

    In order of precedence:

    1. **reference modes** (``pose`` and ``mode``): with the MAC ``m_rl`` of mode ``r``
       to reference mode ``l`` (mass-weighted by the structure's mass, shapes compared
       in the machine frame, as a sweep tracks modes), ``s_r = sum_l m_rl``, the
       reference ratio ``zbar_r = sum_l m_rl zeta_l / s_r`` and the weight
       ``g = t^2 (3 - 2 t)``, ``t = min(1, 2 s_r)``:
       ``zeta_r = g zbar_r + (1 - g) zeta_r'`` with ``zeta_r'`` the ratio of the rules
       below. A mode identified with one reference mode (MAC >= 1/2, none with the other
       references) takes its ratio exactly, however its shape drifts over the travel;
       where two referenced modes mix (a veering of their frequencies) the ratio passes
       from one to the other continuously with the mix;
    2. **labels**: every mode so labelled (an error where no mode of those computed has
       the label);
    3. **bands**: every mode with ``low <= f < high``;
    4. ``per_mode`` by rank, then ``zeta``.

    Within a cluster of repeated frequencies (:data:`CLUSTER`) the ratios are averaged:
    the shapes there are any basis of one subspace."""
    f = np.asarray(frequency_hz, float).ravel()
    k = f.size
    z = np.full(k, damping.zeta)
    n = min(k, len(damping.per_mode))
    z[:n] = damping.per_mode[:n]
    if not damping.modes or k == 0:
        return z if not damping.per_mode else _cluster_mean(z, f)
    structure = system.structure
    for m in damping.modes:
        if m.band is not None:
            z[(f >= m.band[0]) & (f < m.band[1])] = m.zeta
    rules = [m for m in damping.modes if m.label is not None]
    if rules:
        if labels is None or len(labels) != k:
            labels = label_modes(structure, np.asarray(shapes), (2 * np.pi * f) ** 2,
                                 system.placement.frames)
        for m in rules:
            hit = np.array([lab == m.label for lab in labels], dtype=bool)
            if not hit.any():
                where = pose_text(structure.model, system.placement.pose, "the home pose")
                show = min(k, 12)
                there = "; ".join(f"{i + 1}: {lab} ({fr:.4g} Hz)"
                                  for i, (lab, fr) in enumerate(zip(labels[:show], f)))
                raise MachdynError(
                    f"{_entry(structure.model, damping, m)}: no mode at {where} is labelled "
                    f"{m.label!r} (the lowest {show} of the {k} computed there: {there}). "
                    "A label follows the largest motion and changes where modes mix; give "
                    "this mode by a reference mode ('reference: {pose: ..., mode: ...}', "
                    "followed by MAC) or by a band")
            z[hit] = m.zeta
    z = _cluster_mean(z, f)
    refs = [m for m in damping.modes if m.mode is not None]
    if refs:
        if not all(_resolved(m, structure) for m in refs):
            damping = resolve(structure, damping)
            refs = [m for m in damping.modes if m.mode is not None]
        psi = rotate_dofs(system.placement.rotations,
                          np.column_stack([m.shape for m in refs]), inverse=True)
        mac = _mac(np.asarray(shapes, float), psi, structure.M)  # (k, l)
        zl = np.array([m.zeta for m in refs])
        for c in _clusters((2 * np.pi * f) ** 2):
            mc = mac[c].mean(axis=0)  # invariant: the references' projection on the cluster
            s = float(mc.sum())
            if s > 0:
                g = float(_identified(np.array(s)))
                z[c] = g * float(mc @ zl) / s + (1.0 - g) * z[c]
    return z


def _cluster_mean(z: np.ndarray, f: np.ndarray) -> np.ndarray:
    for c in _clusters((2 * np.pi * f) ** 2):
        if c.size > 1:
            z[c] = z[c].mean()
    return z


def modal_ratios(system: System, damping: Damping, modes) -> np.ndarray:
    """:func:`mode_ratios` of the elastic modes of ``modes`` (a
    :class:`~machdyn.analysis.modal.ModalResult` of ``system``), in their order."""
    el = ~np.asarray(modes.rigid, bool)
    if not damping.modes:
        return mode_ratios(system, damping, modes.frequency_hz[el], None)
    labels = tuple(lab for lab, e in zip(modes.labels, el) if e) if modes.labels else None
    return mode_ratios(system, damping, modes.frequency_hz[el], modes.shapes[:, el], labels)


def modal_damping_matrix(system: System, damping: Damping, modes) -> np.ndarray:
    """Reduced matrix of the modal part, ``M_r Phi_r diag(2 zeta_r omega_r) Phi_r' M_r``,
    over the elastic modes of ``modes`` (a :class:`~machdyn.analysis.modal.ModalResult`);
    it gives mode r exactly the ratio ``zeta_r`` (:func:`modal_ratios`) and leaves the
    others' undamped."""
    mr = system.reduced_mass
    elastic = ~modes.rigid
    phi = system.coordinates(modes.shapes[:, elastic])
    coef = 2 * modal_ratios(system, damping, modes) * modes.omega[elastic]
    mphi = np.asarray(mr @ phi)
    return (mphi * coef) @ mphi.T


def reduced_damping(system: System, damping: Damping, modes=None):
    """``C_r = T' C T`` plus, with modal ratios, the modal part over ``modes`` (needed then).
    Dense or sparse like the system; dense when a modal part is added to a sparse one."""
    cr = reduce(system, damping_matrix(system, damping))
    if damping.has_modal:
        if modes is None:
            raise MachdynError("modal damping ratios need the modes (pass modes=)")
        extra = modal_damping_matrix(system, damping, modes)
        cr = (cr.toarray() if sp.issparse(cr) else cr) + extra
    return cr


# ---------------------------------------------------------------- complex modes
@dataclass(frozen=True)
class ComplexModes:
    """Modes of ``M q'' + C q' + K q = 0`` from the state-space eigenproblem.

    Each underdamped mode is a conjugate pair ``lambda = -zeta w_n +- i w_n sqrt(1-zeta^2)``
    of which the one with positive imaginary part is kept: ``natural_frequency_hz`` is
    ``|lambda| / 2 pi``, ``damping_ratio`` ``-Re(lambda) / |lambda|``, ``frequency_hz`` the
    damped frequency ``Im(lambda) / 2 pi``; ascending in ``frequency_hz``. ``shapes``
    (n_dof, n) complex are the displacement parts over the full DOF space.
    ``real_roots`` are the real eigenvalues (1/s): overdamped motions and, at 0, free ones.
    """

    frequency_hz: np.ndarray
    natural_frequency_hz: np.ndarray
    damping_ratio: np.ndarray
    eigenvalues: np.ndarray
    shapes: np.ndarray
    real_roots: np.ndarray


def complex_modes(system: System, damping: Damping, modes=None, cr=None,
                  n: int | None = None) -> ComplexModes:
    """Complex modes of ``(M_r, C_r, K_r)``: the roots of
    ``(lambda^2 M + lambda C + K) q = 0``, dense.

    **Well-scaled form.** The pencil ``[[0, I], [-K, -C]] z = lambda [[I, 0], [0, M]] z``
    loses up to seven digits on the higher modes where joints are stiff or DOF carry no
    mass (its infinite eigenvalues and its scale spread of 1e12). It is solved instead in
    the inverse form about a shift ``sigma``: with ``mu = 1 / (lambda - sigma)``,
    ``Q(sigma) = K + sigma C + sigma^2 M = L L'`` (Cholesky) and ``x = L'^-1 p``,

        mu^2 p + mu L^-1 (C + 2 sigma M) L'^-1 p + L^-1 M L'^-1 p = 0,

    a standard eigenproblem of size 2n (balanced, LAPACK geev) whose largest ``mu`` are
    the lowest modes, accurate relative to the lowest mode whatever the stiffest part is,
    as :func:`machdyn.analysis.modal.modal`'s inverse form. DOF without mass give
    ``mu = 0`` and drop out (below 1e-11 of the largest ``|mu|``, they are not resolved).
    ``sigma`` is 0, or where there are free motions the lowest elastic undamped circular
    frequency, which makes ``Q(sigma)`` positive definite by structure.

    **Refinement.** Each eigenvalue is then the root nearest it of the quadratic
    Rayleigh functional ``(x' M x) l^2 + (x' C x) l + x' K x = 0`` (the unconjugated
    transpose: the problem is complex symmetric), whose error is of second order in the
    eigenvector's: damped frequencies and damping ratios come to about 1e-13 relative
    (docs/validation.md).

    ``cr`` may pass ``C_r``; ``modes`` (undamped) is needed for a modal part. ``n`` keeps
    the lowest ``n`` modes.
    """
    from ..mechanism import free_motions
    from .modal import UNRESOLVED, _complement, modal

    mr, kr = system.reduced()
    size = kr.shape[0]
    if size > COMPLEX_MODES_MAX_DOF:
        raise MachdynError(f"complex modes are dense: {size} DOF is more than "
                           f"{COMPLEX_MODES_MAX_DOF}")
    if cr is None:
        cr = reduced_damping(system, damping, modes)
    m, k, c = (x.toarray() if sp.issparse(x) else np.asarray(x, dtype=float)
               for x in (mr, kr, cr))
    free = system.free or free_motions(system)
    rigid, held = system.coordinates(free.basis), system.coordinates(free.massless)
    sigma, basis, n_zero = 0.0, None, 0
    if rigid.shape[1] or held.shape[1]:
        undamped = modes if modes is not None and np.any(~modes.rigid) else modal(
            system, n=free.count + 1, label=False)
        elastic = undamped.omega[~undamped.rigid]
        w1 = float(elastic[0]) if elastic.size else 1.0
        # free motions that no damper acts on (R' C R, 1/s for mass-orthonormal R, below
        # 1e-10 of the lowest elastic circular frequency; massless ones with C H = 0 to
        # round-off of C) are roots at 0, twice, and every other eigenvector is
        # mass-orthogonal to them: deflated exactly. Damped free motions stay, with a shift.
        g, u = np.linalg.eigh(0.5 * (rigid.T @ c @ rigid + (rigid.T @ c @ rigid).T)) \
            if rigid.shape[1] else (np.zeros(0), np.zeros((0, 0)))
        still = g <= 1e-10 * w1
        r_u = rigid @ u[:, still]
        h_u = held[:, np.linalg.norm(c @ held, axis=0) <= 1e-12 * max(
            np.linalg.norm(c), np.finfo(float).tiny)] if held.shape[1] else held
        n_zero = 2 * r_u.shape[1]
        if r_u.shape[1] or h_u.shape[1]:
            basis = _complement(m, r_u, h_u)
            m, k, c = (basis.T @ a @ basis for a in (m, k, c))
        if r_u.shape[1] < rigid.shape[1] or h_u.shape[1] < held.shape[1]:
            sigma = w1
    dim = k.shape[0]
    q = k + sigma * c + sigma**2 * m
    try:
        low = la.cholesky(0.5 * (q + q.T), lower=True)
    except la.LinAlgError:
        raise MachdynError("complex modes: K + sigma C + sigma^2 M is not positive definite "
                           "(a free motion that the structure does not show?)") from None

    def inner(a):  # L^-1 a L'^-1
        t = la.solve_triangular(low, a, lower=True)
        t = la.solve_triangular(low, t.T, lower=True)
        return 0.5 * (t + t.T)

    mt, ct = inner(m), inner(c + 2 * sigma * m)
    eye, zero = np.eye(dim), np.zeros((dim, dim))
    mu, vec = np.linalg.eig(np.block([[zero, eye], [-mt, -ct]]))
    big = np.abs(mu) > UNRESOLVED * np.abs(mu).max(initial=0.0)
    mu, vec = mu[big], vec[:dim, big]
    x = la.solve_triangular(low, vec, lower=True, trans="T")
    lam = sigma + 1.0 / mu
    # LAPACK returns real eigenvalues of a real matrix with a zero imaginary part exactly
    real = mu.imag == 0
    real_roots = np.sort(np.concatenate(
        [np.zeros(n_zero), _refined(lam[real], x[:, real], m, c, k).real]))
    up = mu.imag < 0                    # Im(1 / mu) > 0: the upper one of each pair
    lam, x = _refined(lam[up], x[:, up], m, c, k), x[:, up]
    if basis is not None:
        x = basis @ x
    order = np.argsort(lam.imag)
    lam, x = lam[order], x[:, order]
    if n is not None:
        lam, x = lam[:n], x[:, :n]
    wn = np.abs(lam)
    shapes = np.asarray(system.expand(x))
    return ComplexModes(lam.imag / (2 * np.pi), wn / (2 * np.pi), -lam.real / wn, lam,
                        shapes, real_roots)


def _refined(lam: np.ndarray, x: np.ndarray, m, c, k) -> np.ndarray:
    """Each ``lam[j]`` replaced by the root nearest it of the quadratic Rayleigh functional
    ``(x' M x) l^2 + (x' C x) l + (x' K x) = 0`` of its vector ``x[:, j]`` (unconjugated:
    ``M``, ``C`` and ``K`` are real symmetric). The error of the root is of second order in
    the vector's error. A root that moved by more than 1e-6 of ``|lam|`` (a vector whose
    ``x' M x`` vanishes, as for a DOF with next to no mass) keeps the first value."""
    if not lam.size:
        return lam
    a = np.einsum("ij,ij->j", x, m @ x)
    b = np.einsum("ij,ij->j", x, c @ x)
    cc = np.einsum("ij,ij->j", x, k @ x)
    with np.errstate(all="ignore"):
        disc = np.sqrt(b * b - 4 * a * cc + 0j)
        # the two roots without cancellation: q = -(b + s disc) / 2, roots q / a, cc / q
        s = np.where(np.abs(b + disc) >= np.abs(b - disc), 1.0, -1.0)
        qq = -0.5 * (b + s * disc)
        roots = np.stack([qq / a, cc / qq])
    near = roots[np.argmin(np.abs(roots - lam), axis=0), np.arange(lam.size)]
    good = np.isfinite(near) & (np.abs(near - lam) <= 1e-6 * np.abs(lam))
    out = np.where(good, near, lam)
    return np.where(lam.imag == 0, out.real + 0j, out) if np.iscomplexobj(lam) else out
