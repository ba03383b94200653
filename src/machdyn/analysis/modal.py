"""Undamped modal analysis at one pose.

The eigenproblem is solved in its inverse ("compliance") form, ``M x = mu (K + s M) x``
with ``mu = 1 / (lambda + s)``: the lowest modes are the largest ``mu``, whose accuracy is
set by the compliance of the structure, not by its stiffest part. A stiff spring (a
"weld" of 1e15 N/m, a short sub-element near a node) then has a tiny ``mu`` and leaves the
low modes alone, where the usual form ``K x = lambda M x`` loses them to round-off of the
largest eigenvalue. Rigid-body modes and mechanisms are found from the structure
(:mod:`machdyn.mechanism`) and deflated exactly: the solver never has to decide whether a
small eigenvalue is zero.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as la
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.linalg import lapack

from ..errors import MachdynError
from ..labels import label_modes
from ..mechanism import FreeMotions, free_motions
from ..system import System

#: Joint stiffness this many times that of what it joins: the lowest modes lose accuracy
#: (about 1e-16 times the ratio) to round-off in the assembled stiffness.
STIFF_RATIO = 1e10


@dataclass(frozen=True)
class ModalResult:
    """Natural frequencies and mass-normalised mode shapes.

    ``frequency_hz`` (n,), ascending; ``shapes`` (n_dof, n) over the full DOF space with
    ``shapes.T @ M @ shapes = I``; ``labels`` one per mode; ``rigid`` marks rigid-body or
    mechanism modes (frequency 0) and ``mechanisms`` says in words what is free;
    ``warnings`` notes where conditioning limits the accuracy.
    """

    pose: dict[str, float]
    frequency_hz: np.ndarray
    shapes: np.ndarray
    labels: tuple[str, ...]
    rigid: np.ndarray
    mechanisms: tuple[str, ...]
    n_dof: int
    solver: str
    warnings: tuple[str, ...] = ()

    @property
    def omega(self) -> np.ndarray:
        return 2 * np.pi * self.frequency_hz


def _shift(kr, mr) -> float:
    """A positive shift below the lowest elastic eigenvalue's order: a hundredth of the
    smallest diagonal ratio K_ii / M_ii (a Rayleigh bound on the lowest eigenvalue), for
    the sparse solver's shift-invert only, where it sets how fast ARPACK converges, not
    the accuracy (the dense solver deflates free motions instead: :func:`_complement`)."""
    kd = np.asarray(kr.diagonal()).ravel()
    md = np.asarray(mr.diagonal()).ravel()
    ok = (md > 0) & (kd > 0)
    if not ok.any():
        return 1.0
    return 1e-2 * float(np.min(kd[ok] / md[ok]))


def _hold(kr, massless_r):
    """Hold the free motions that carry no inertia (unit stiffness on those directions):
    nothing else acts on them, so the other modes are unchanged."""
    if massless_r.shape[1] == 0:
        return kr
    add = massless_r @ massless_r.T
    return kr + (sp.csr_matrix(add) if sp.issparse(kr) else add)


def _largest(a: np.ndarray, b: np.ndarray, n: int):
    """The ``n`` largest eigenpairs of ``a x = mu b x`` (LAPACK dsygvx, ascending), or
    ``(None, None)`` when ``b`` is not positive definite."""
    size = a.shape[0]
    mu, vec, found, _, info = lapack.dsygvx(a, b, itype=1, jobz="V", range="I", uplo="L",
                                            il=size - n + 1, iu=size)
    if info != 0 or found != n:
        return None, None
    return mu[:n], vec[:, :n]


def _complement(m: np.ndarray, rigid_r: np.ndarray, held_r: np.ndarray) -> np.ndarray:
    """An orthonormal basis ``N`` of the vectors ``x`` with ``R' M x = 0`` and ``H' x = 0``:
    the elastic modes, free of the free motions ``R`` (mass-orthonormal) and of the massless
    ones ``H`` (which carry no mass, so a mode is defined up to them and may be taken
    orthogonal to them). ``N' K N`` is positive definite by structure: the only motions
    that ``K`` does not resist are ``R`` and ``H``, and ``N`` holds neither."""
    w = np.hstack([m @ rigid_r, held_r])
    q, _ = la.qr(w, mode="full")
    return q[:, w.shape[1]:]


#: Modes whose inverse-form eigenvalue ``mu = 1 / lambda`` is below this fraction of the
#: largest are not resolved: ``mu`` carries an absolute error of about 1e-16 of the
#: largest, so such a mode's frequency (over 3e5 times the lowest elastic one) has no
#: correct digit. They are DOF with (nearly) no mass, such as the bubble of a point
#: 1e-9 of an element from a node, and are left out, with a note.
UNRESOLVED = 1e-11


def eigensolve(kr, mr, n: int, rigid_r: np.ndarray,
               factor=None, held_r: np.ndarray | None = None
               ) -> tuple[np.ndarray, np.ndarray, str]:
    """Lowest ``n`` elastic eigenpairs of ``kr x = lam mr x``, the M-orthonormal free
    motions ``rigid_r`` and the massless free motions ``held_r`` (reduced space) deflated.
    Dense: LAPACK on the inverse form in the complement of the free motions
    (:func:`_complement`), so no shift and no decision on round-off is needed; sparse:
    ARPACK shift-invert, about 0 with ``factor`` (an object whose ``solve(b)`` is
    ``kr^-1 b``, e.g. the static solution's) where there are no free motions. Fewer than
    ``n`` pairs come back where the rest are not resolved (:data:`UNRESOLVED`)."""
    size = kr.shape[0]
    r = rigid_r.shape[1]
    held_r = np.zeros((size, 0)) if held_r is None else held_r
    n = min(n, size - r - held_r.shape[1])
    if n <= 0:
        return np.zeros(0), np.zeros((size, 0)), "none"
    if sp.issparse(kr) and n + r < size - 1:
        # shift-invert about 0 (K is positive definite without free motions), else just
        # below 0: the shift only sets how fast ARPACK converges, not the accuracy
        s = 0.0 if r == 0 else _shift(kr, mr)
        sigma = 0.0 if r == 0 else -1e-4 * s
        opinv = None
        if factor is not None and r == 0:  # K is factorised already: (K - 0 M)^-1
            opinv = spla.LinearOperator(kr.shape, matvec=factor.solve, dtype=float)
        # a fixed start vector, so that the result does not change from run to run (a
        # random one moved a nearly repeated pair of a 9,384-DOF grid by 2e-7), and a few
        # pairs beyond those wanted, which converge last and are dropped
        v0 = np.random.default_rng(0).standard_normal(size)
        extra = min(4, size - 2 - (n + r))
        lam, vec = spla.eigsh(kr.tocsc(), k=n + r + extra, M=mr.tocsc(), sigma=sigma,
                              which="LM", OPinv=opinv, v0=v0)
        order = np.argsort(lam)
        lam, vec = lam[order], vec[:, order]
        if r:  # drop the r vectors in the span of the known free motions
            overlap = np.linalg.norm(rigid_r.T @ (mr @ vec), axis=0)
            keep = np.sort(np.argsort(overlap)[: n + extra])
            lam, vec = lam[keep], vec[:, keep]
        lam, vec = lam[:n], vec[:, :n]
        vec = vec / np.sqrt(np.einsum("ij,ij->j", vec, mr @ vec))
        return lam, vec, "sparse (ARPACK shift-invert)"
    k = kr.toarray() if sp.issparse(kr) else np.asarray(kr)
    m = mr.toarray() if sp.issparse(mr) else np.asarray(mr)
    basis = None
    if r or held_r.shape[1]:
        basis = _complement(m, rigid_r, held_r)
        k, m = basis.T @ k @ basis, basis.T @ m @ basis
        k, m = 0.5 * (k + k.T), 0.5 * (m + m.T)
        n = min(n, k.shape[0])
    mu, vec = _largest(m, k, n)
    s = 0.0
    if mu is None:
        # K is not numerically positive definite without free motions (joints so stiff
        # that round-off dominates: conditioning_warnings says which): shift
        s = _shift(k, m)
        mu, vec = _largest(m, k + s * m, n)
        if mu is None:
            raise la.LinAlgError("K + s M is not positive definite")
    mu, vec = mu[::-1], vec[:, ::-1]
    keep = mu > UNRESOLVED * mu[0] if mu.size else mu > 0
    mu, vec = mu[keep], vec[:, keep]
    lam = 1.0 / mu - s
    if basis is not None:
        vec = basis @ vec
        m = mr.toarray() if sp.issparse(mr) else np.asarray(mr)
    vec = vec / np.sqrt(np.einsum("ij,ij->j", vec, m @ vec))
    return lam, vec, "dense (LAPACK, inverse form)"


def conditioning_warnings(system: System) -> tuple[str, ...]:
    """Joints so much stiffer than the bodies they join that round-off in the assembled
    stiffness limits the accuracy of the lowest modes (about 1e-16 times the ratio).

    The ratio at each of a joint's DOF is its own diagonal stiffness over what the rest of
    the model puts there: the bodies (and bubbles) plus every other joint, summed from
    their own terms. Taking the rest as the assembled diagonal minus the joint's own would
    leave round-off where nothing else acts (a rigid body that one bearing holds), and one
    ulp would read as a ratio of 1e16. DOF where nothing else acts have no ratio."""
    conns = [(c, kt) for c, kt in zip(system.placement.connections, system.tangents)
             if c.dofs.size]
    if not conns:
        return ()
    st = system.structure
    rest = np.asarray(st.K.diagonal(), dtype=float).ravel().copy()
    ir, ic, ik, _ = system.placement.interior
    on = ir == ic
    np.add.at(rest, ir[on], ik[on])
    owns = [np.einsum("ik,ij,jk->k", c.B, kt, c.B) for c, kt in conns]  # diag of B' K B
    # every joint's share at each DOF, and the leave-one-out sums from the shares alone
    share = {}
    for j, ((c, _), own) in enumerate(zip(conns, owns)):
        for dof, v in zip(c.dofs.tolist(), own.tolist()):
            share.setdefault(dof, []).append((j, v))
    out = []
    for j, ((c, _), own) in enumerate(zip(conns, owns)):
        others = np.array([rest[d] + sum(v for i, v in share[d] if i != j)
                           for d in c.dofs.tolist()])
        ok = others > 0
        if not ok.any():
            continue
        ratio = float(np.max(own[ok] / others[ok]))
        if ratio > STIFF_RATIO:
            out.append(f"joint {c.name!r} is {ratio:.1e} times stiffer than what it joins; "
                       f"the lowest modes are accurate to about {1e-16 * ratio:.0e} only. "
                       "For a rigid connection use a fixed joint (type: fixed), with "
                       "'release' for hinges")
    return tuple(out)


def modal(system: System, n: int = 10, label: bool = True,
          free: FreeMotions | None = None, check: bool | None = None) -> ModalResult:
    """The first ``n`` undamped modes of ``system``: its free motions (rigid-body modes or
    mechanisms, frequency 0, described by body and direction in ``mechanisms``) and then
    the lowest elastic modes.

    Free motions are not an error here (a free–free structure is valid). ``label=False``
    leaves ``labels`` empty (sweeps label only the modes they report). ``free`` may pass
    the free motions when already known. ``check`` runs :func:`conditioning_warnings`
    (by default when labelling).
    """
    if n < 1:
        raise MachdynError(f"the number of modes must be >= 1, got {n}")
    mr, kr = system.reduced()
    if kr.shape[0] == 0:
        raise MachdynError("the model has no degrees of freedom (only ground?)")
    free = free or system.free or free_motions(system)
    rigid_r = system.coordinates(free.basis)
    held = system.coordinates(free.massless)
    kr = _hold(kr, held)
    n_rigid = min(free.count, n)
    factor = system.factor if held.shape[1] == 0 else None  # of K as it is, not as held
    try:
        lam, vec, solver = eigensolve(kr, mr, n - n_rigid, rigid_r, factor, held)
    except (la.LinAlgError, RuntimeError, ValueError) as exc:
        raise MachdynError(f"eigenvalue solution failed: {exc}") from exc
    asked = min(n - n_rigid, kr.shape[0] - rigid_r.shape[1] - held.shape[1])
    unresolved = asked - lam.size
    shapes = np.hstack([free.basis[:, :n_rigid], np.asarray(system.expand(vec))])
    lam = np.concatenate([np.zeros(n_rigid), lam])
    rigid = np.arange(lam.size) < n_rigid
    st = system.structure
    labels = ("rigid-body motion",) * n_rigid + label_modes(
        st, shapes[:, n_rigid:], lam[n_rigid:], system.placement.frames) if label else ()
    freq = np.sqrt(np.clip(lam, 0.0, None)) / (2 * np.pi)
    warnings = system.warnings + (conditioning_warnings(system)
                                  if (label if check is None else check) else ())
    if unresolved > 0:
        warnings += (f"{unresolved} of the {asked} elastic modes asked for are not resolved "
                     f"(above {np.sqrt(lam[0] / UNRESOLVED) / (2 * np.pi):.3g} Hz, over "
                     f"{1 / np.sqrt(UNRESOLVED):.1e} times the lowest: DOF with next to no "
                     "mass) and are left out",) if lam.size else ()
    return ModalResult(system.placement.pose, freq, shapes, labels, rigid, free.sentences,
                       system.n_dof, solver, warnings)
