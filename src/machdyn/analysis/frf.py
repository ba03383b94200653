"""Frequency response functions (receptance, m/N) between named points and directions.

A :class:`Channel` is a point and a direction (``x, y, z`` translations, ``rx, ry, rz``
rotations, global frame), absolute or relative to a second point. As an output it reads
``u_a - u_b`` (``u_b`` = 0 when absolute); as an input it is a unit force (moment) at ``a``
and the equal and opposite one at ``b`` (as cutting forces act between tool and workpiece).
Both are the same full-space vector ``s = s_a - s_b`` with ``s_p[dofs] = G[d, :]``, so
``H_oi = s_o' (K - w^2 M + i w C)^-1 s_i`` (reduced by ``T``), in m/N (rad/(N m) for
rotations), arrays ``H[out, in, freq]``.

Two methods:

- ``"modal"``: superposition of the mass-normalised modes of :func:`machdyn.modal`,
  ``H = sum_r phi_o,r phi_i,r / (w_r^2 - w^2 + i w c_r)`` with the modal damping
  ``c_r = 2 zeta_r w_r + alpha + beta w_r^2 + phi_r' C_j phi_r`` (the last term, joint
  dampers projected on the mode, is exact only for proportional dampers), plus the static
  **residual** of the truncated modes, ``s_o' K^-1 s_i - sum_r phi_o,r phi_i,r / w_r^2``
  (exact static compliance from the factorised ``K_r``, minus the kept modes' static part),
  added at every frequency. Without the residual, ``H(0)`` misses the truncated modes' part.
- ``"direct"``: ``(K_r - w^2 M_r + i w C_r) x = T' s_i`` solved at each frequency (dense LU
  or sparse SuperLU), exact for any damping; a modal part of the damping becomes
  ``M_r Phi diag(2 zeta w) Phi' M_r`` over the computed modes.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from dataclasses import dataclass

import numpy as np
import scipy.linalg as la
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import MachdynError
from ..system import System
from .damping import NONE, Damping, damping_matrix, modal_ratios, reduced_damping

DIRECTIONS = ("x", "y", "z", "rx", "ry", "rz")


@dataclass(frozen=True)
class Channel:
    """A point and a direction, absolute or relative to ``relative_to``."""

    point: str
    direction: str
    relative_to: str | None = None

    def __post_init__(self):
        d = str(self.direction).lower()
        if d not in DIRECTIONS:
            raise MachdynError(f"unknown direction {self.direction!r}; use one of "
                               f"{', '.join(DIRECTIONS)}")
        object.__setattr__(self, "direction", d)

    @property
    def name(self) -> str:
        """``tcp:x`` or ``tcp-table:x`` (relative)."""
        rel = f"-{self.relative_to}" if self.relative_to else ""
        return f"{self.point}{rel}:{self.direction}"

    @property
    def index(self) -> int:
        return DIRECTIONS.index(self.direction)


def channel_vector(system: System, channel: Channel) -> np.ndarray:
    """The full-space vector ``s`` of a channel (see the module docstring)."""
    pts = system.placement.points
    s = np.zeros(system.n_dof)
    for name, sign in ((channel.point, 1.0), (channel.relative_to, -1.0)):
        if name is None:
            continue
        if name not in pts:
            raise MachdynError(f"unknown point {name!r}; the model's points are {sorted(pts)}")
        a = pts[name]
        np.add.at(s, a.dofs, sign * a.G[channel.index])
    return s


def frequency_lines(fmax_hz: float, lines: int) -> np.ndarray:
    """``lines + 1`` frequencies 0, df, ..., fmax (Hz) with ``df = fmax / lines``, as an
    analyser's baseband (512 Hz and 1024 lines: 0.5 Hz steps)."""
    if not (np.isfinite(fmax_hz) and fmax_hz > 0) or int(lines) < 1:
        raise MachdynError(f"need fmax > 0 Hz and lines >= 1, got {fmax_hz} and {lines}")
    return np.arange(int(lines) + 1) * (float(fmax_hz) / int(lines))


@dataclass(frozen=True)
class FRF:
    """Receptance ``H[out, in, freq]`` (m/N, complex) at ``frequency_hz`` (f,).

    ``mode_frequency_hz`` are the undamped modes used or computed (for the mode that sets
    the dynamic stiffness); ``notes`` say what was left out (e.g. no residual)."""

    frequency_hz: np.ndarray
    H: np.ndarray
    outputs: tuple[Channel, ...]
    inputs: tuple[Channel, ...]
    method: str
    mode_frequency_hz: np.ndarray | None = None
    notes: tuple[str, ...] = ()
    #: the minimum dynamic stiffness of each direct channel, located between the lines on
    #: the exact response (:func:`refined_minima`; set by :func:`frf`, None for an FRF of
    #: samples only, e.g. one read from a file)
    minima: tuple | None = None

    def columns(self) -> dict[str, np.ndarray]:
        """CSV columns: ``frequency_hz``, then per pair ``<out>/<in>_re_m_per_N``,
        ``_im_m_per_N``, ``_mag_m_per_N`` and ``_phase_deg`` (names as :attr:`Channel.name`)."""
        cols = {"frequency_hz": np.asarray(self.frequency_hz, float)}
        for o, co in enumerate(self.outputs):
            for i, ci in enumerate(self.inputs):
                h, key = self.H[o, i], f"{co.name}/{ci.name}"
                cols[f"{key}_re_m_per_N"] = h.real
                cols[f"{key}_im_m_per_N"] = h.imag
                cols[f"{key}_mag_m_per_N"] = np.abs(h)
                cols[f"{key}_phase_deg"] = np.degrees(np.angle(h))
        return cols

    def to_json(self) -> dict:
        """``{"method", "frequency_hz": [f], "outputs": [name], "inputs": [name], "notes",
        "frf": [{"output", "input", "re_m_per_N": [f], "im_m_per_N": [f]}],
        "dynamic_stiffness": [{"channel", "min_N_per_m", "frequency_hz", "mode",
        "mode_frequency_hz"}]}`` (non-finite values as null)."""
        def fin(a):
            return [float(x) if np.isfinite(x) else None for x in np.asarray(a, float)]

        pairs = [{"output": co.name, "input": ci.name, "re_m_per_N": fin(self.H[o, i].real),
                  "im_m_per_N": fin(self.H[o, i].imag)}
                 for o, co in enumerate(self.outputs) for i, ci in enumerate(self.inputs)]
        ds = [{"channel": d.channel.name, "min_N_per_m": d.min_N_per_m,
               "frequency_hz": d.frequency_hz, "mode": d.mode,
               "mode_frequency_hz": d.mode_frequency_hz} for d in dynamic_stiffness(self)]
        return {"method": self.method, "frequency_hz": fin(self.frequency_hz),
                "outputs": [c.name for c in self.outputs],
                "inputs": [c.name for c in self.inputs], "notes": list(self.notes),
                "frf": pairs, "dynamic_stiffness": ds}

    def at(self, output: Channel | str, input: Channel | str | None = None) -> np.ndarray:
        """The FRF (f,) of one pair, by channel or channel name (input default: output)."""
        o = _find(self.outputs, output)
        i = _find(self.inputs, output if input is None else input)
        return self.H[o, i]


def _find(channels, c) -> int:
    names = [x.name for x in channels]
    key = c.name if isinstance(c, Channel) else c
    if key not in names:
        raise MachdynError(f"no channel {key!r}; there are {names}")
    return names.index(key)


def _held_stiffness(system: System):
    """``K_r`` with the free motions without inertia held (unit stiffness on them)."""
    from ..mechanism import free_motions

    kr = system.reduced_stiffness
    free = system.free or free_motions(system)
    held = system.coordinates(free.massless)
    if held.shape[1]:
        add = held @ held.T
        kr = kr + (sp.csr_matrix(add) if sp.issparse(kr) else add)
    return kr, free


def static_compliance(system: System, outputs, inputs) -> np.ndarray:
    """``s_o' K^-1 s_i`` (out, in) from the factorised reduced stiffness (m/N)."""
    from .static import Factorised

    kr, _ = _held_stiffness(system)
    fac = Factorised(system, kr=kr)
    si = np.column_stack([system.restrict(channel_vector(system, c)) for c in inputs])
    so = np.column_stack([system.restrict(channel_vector(system, c)) for c in outputs])
    x = fac.solve(si)
    return so.T @ np.asarray(x).reshape(si.shape)


def _channels(system: System, xs) -> tuple[Channel, ...]:
    """Channels from ``Channel`` objects or names ``point:dir`` / ``point-other:dir`` (a
    name with a '-' that is itself a point is read as that point)."""
    out = []
    for x in xs:
        if isinstance(x, Channel):
            out.append(x)
            continue
        if ":" not in str(x):
            raise MachdynError(f"a channel is 'point:direction', got {x!r}")
        p, d = str(x).rsplit(":", 1)
        rel = None
        if p not in system.placement.points and "-" in p:
            p, rel = p.split("-", 1)
        out.append(Channel(p, d, rel))
    return tuple(out)


def frf(system: System, outputs, inputs=None, frequency_hz=None, *, method: str = "modal",
        damping: Damping = NONE, modes=None, n_modes: int = 30,
        residual: bool = True) -> FRF:
    """Receptance between channels (``Channel`` or names ``"tcp:x"``, ``"tcp-table:x"``).

    ``inputs`` default to ``outputs`` (direct and cross FRFs). ``modes`` may pass a
    :class:`~machdyn.analysis.modal.ModalResult` of this system; otherwise ``n_modes`` are
    computed (always for ``"modal"``, for ``"direct"`` only when the damping has a modal
    part). See the module docstring for the formulas.
    """
    outs = _channels(system, outputs)
    ins = outs if inputs is None else _channels(system, inputs)
    if not outs or not ins:
        raise MachdynError("an FRF needs at least one output and one input")
    f = np.asarray(frequency_hz, dtype=float).ravel()
    if f.size == 0 or not np.all(np.isfinite(f)) or np.any(f < 0):
        raise MachdynError("FRF frequencies must be finite and >= 0 Hz")
    if method not in ("modal", "direct"):
        raise MachdynError(f"unknown FRF method {method!r}; use 'modal' or 'direct'")
    if modes is None and (method == "modal" or damping.has_modal):
        from .modal import modal

        modes = modal(system, n_modes, label=False, check=False)
    if method == "modal":
        rec = modal_receptance(system, outs, ins, damping=damping, modes=modes,
                               residual=residual)
        res, response, bound = rec.at(f), (lambda x: rec.at(x).H), rec.peak_bound
    else:
        bound = None
        res = _direct_frf(system, outs, ins, f, damping, modes)

        def response(x):
            return _direct_frf(system, outs, ins, x, damping, modes).H
    # the minimum dynamic stiffness at the resonance, not at the nearest line
    extra = () if modes is None else modes.frequency_hz[~modes.rigid]
    return dataclasses.replace(res, minima=refined_minima(res, response, extra, bound))


@dataclass(frozen=True)
class ModalReceptance:
    """The modal superposition of :func:`frf` prepared once for a set of channels, to be
    evaluated at any frequencies (:meth:`at`): modal participations ``po``, ``pi``, modal
    frequencies ``wr`` (rad/s) and damping ``c`` (1/s), and the residual ``correction``
    (out, in; m/N) of the truncated modes, with the static compliance ``static`` (None
    without residual)."""

    outputs: tuple
    inputs: tuple
    po: np.ndarray
    pi: np.ndarray
    wr: np.ndarray
    c: np.ndarray
    correction: np.ndarray | None
    static: np.ndarray | None
    mode_hz: np.ndarray
    notes: tuple[str, ...]

    def at(self, frequency_hz) -> FRF:
        f = np.asarray(frequency_hz, dtype=float).ravel()
        w = 2 * np.pi * f
        denom = (self.wr[:, None] ** 2 - w[None, :] ** 2
                 + 1j * w[None, :] * self.c[:, None])  # (r, f)
        with np.errstate(divide="ignore", invalid="ignore"):
            h = np.einsum("or,ir,rf->oif", self.po, self.pi, 1.0 / denom)
        if self.correction is not None:
            h = h + self.correction[:, :, None]
        return FRF(f, h, self.outputs, self.inputs, "modal", self.mode_hz, self.notes)

    def peak_bound(self, f_lo, f_hi, o, i) -> np.ndarray:
        """An upper bound of ``|H[o, i]|`` (m/N) over each band ``[f_lo, f_hi]`` (Hz; arrays
        of bands and of output and input indices): every mode's term at its largest in
        the band, ``|po pi| / min |w_r^2 - w^2 + i w c_r|`` (the minimum of a parabola in
        ``w^2``), plus the residual. Infinite where an undamped mode lies in the band."""
        ua = (2 * np.pi * np.asarray(f_lo, float)) ** 2
        ub = (2 * np.pi * np.asarray(f_hi, float)) ** 2
        o, i = np.asarray(o), np.asarray(i)
        w2, c2 = self.wr**2, self.c**2
        u = np.clip((w2 - 0.5 * c2)[None, :], ua[:, None], ub[:, None])  # (band, r)
        d2 = (w2[None, :] - u) ** 2 + u * c2[None, :]
        a = np.abs(self.po[o] * self.pi[i])  # (band, r)
        term = np.full(d2.shape, np.inf)
        np.divide(a, np.sqrt(d2), out=term, where=d2 > 0)
        term[a == 0] = 0.0
        out = term.sum(axis=1)
        if self.correction is not None:
            out = out + np.abs(self.correction[o, i])
        return out


def modal_receptance(system: System, outputs, inputs=None, *, damping: Damping = NONE,
                     modes=None, residual: bool = True) -> ModalReceptance:
    """:func:`frf`'s modal superposition for these channels, prepared once (``modes``: a
    :class:`~machdyn.analysis.modal.ModalResult` of ``system``)."""
    outs = _channels(system, outputs)
    ins = outs if inputs is None else _channels(system, inputs)
    phi = modes.shapes
    so = np.column_stack([channel_vector(system, c) for c in outs])
    si = np.column_stack([channel_vector(system, c) for c in ins])
    po, pi = so.T @ phi, si.T @ phi  # (out, r), (in, r)
    wr = modes.omega.copy()
    wr[modes.rigid] = 0.0
    elastic = ~modes.rigid
    c = np.zeros(wr.size)
    c[elastic] = 2 * modal_ratios(system, damping, modes) * wr[elastic]
    c += damping.alpha + damping.beta * wr**2
    # joint dampers and the modal bodies' own damping, by their modal projection
    cj = damping_matrix(system, Damping(joints=damping.joints,
                                        law_damping=damping.law_damping))
    c += np.einsum("ir,ir->r", phi, np.asarray(cj @ phi))
    notes = []
    correction = static = None
    if residual:
        if modes.rigid.any():
            notes.append("no residual: the system has free motions (K is singular)")
        else:
            static = static_compliance(system, outs, ins)
            correction = static - np.einsum("or,ir,r->oi", po, pi, 1.0 / wr**2)
    else:
        notes.append("no residual compensation of the truncated modes")
    return ModalReceptance(outs, ins, po, pi, wr, c, correction, static,
                           modes.frequency_hz.copy(), tuple(notes))


def _direct_frf(system, outs, ins, f, damping, modes) -> FRF:
    mr = system.reduced_mass
    kr, _ = _held_stiffness(system)
    cr = reduced_damping(system, damping, modes)
    so = np.column_stack([system.restrict(channel_vector(system, c)) for c in outs])
    si = np.column_stack([system.restrict(channel_vector(system, c)) for c in ins])
    h = np.empty((len(outs), len(ins), f.size), dtype=complex)
    sparse = sp.issparse(kr) and sp.issparse(cr)
    if not sparse:
        m, k, cc = (x.toarray() if sp.issparse(x) else np.asarray(x, float) for x in (mr, kr, cr))
    else:
        m, k, cc = (sp.csc_matrix(x) for x in (mr, kr, cr))
    for j, fj in enumerate(f):
        w = 2 * np.pi * fj
        z = k - w * w * m + 1j * w * cc
        try:
            with warnings.catch_warnings():
                # an exactly singular z: an undamped mode's own frequency (a sample the
                # minimum search adds), where the response is infinite
                warnings.simplefilter("error", la.LinAlgWarning)
                if sparse:
                    x = spla.splu(sp.csc_matrix(z)).solve(si.astype(complex))
                else:
                    x = la.lu_solve(la.lu_factor(z, check_finite=False), si,
                                    check_finite=False)
        except (RuntimeError, la.LinAlgError, la.LinAlgWarning, ValueError):
            x = np.full(si.shape, np.nan + 0j)
        h[:, :, j] = so.T @ x
    mf = None if modes is None else modes.frequency_hz.copy()
    return FRF(f, h, outs, ins, "direct", mf)


def point_frf(system: System, at: str, directions=("x",), *, response_at: str | None = None,
              relative_to: str | None = None, fmax_hz: float = 512.0, lines: int = 1024,
              method: str = "modal", damping: Damping = NONE, modes=None,
              n_modes: int = 30, residual: bool = True) -> FRF:
    """The FRF of the ``machdyn frf`` command: inputs at ``at`` (relative to ``relative_to``)
    in each of ``directions``, outputs at ``response_at`` (default ``at``, relative to the
    same point) in the same directions; direct and cross between the directions, on
    :func:`frequency_lines` ``(fmax_hz, lines)``."""
    dirs = [directions] if isinstance(directions, str) else list(directions)
    ins = [Channel(at, d, relative_to) for d in dirs]
    outs = ins if response_at in (None, at) else [Channel(response_at, d, relative_to)
                                                  for d in dirs]
    return frf(system, outs, ins, frequency_lines(fmax_hz, lines), method=method,
               damping=damping, modes=modes, n_modes=n_modes, residual=residual)


# ---------------------------------------------------------------- dynamic stiffness
@dataclass(frozen=True)
class DynamicStiffness:
    """Minimum over frequency of ``|1 / H_dd|`` (N/m) of one direct channel, the frequency
    (Hz) where it occurs and the nearest mode (1-based, in the order of the modes given)."""

    channel: Channel
    min_N_per_m: float
    frequency_hz: float
    mode: int | None
    mode_frequency_hz: float | None


def _nearest_mode(modes, f_hz: float) -> tuple[int | None, float | None]:
    if modes is None or not len(modes):
        return None, None
    r = int(np.argmin(np.abs(np.asarray(modes, float) - f_hz)))
    return r + 1, float(modes[r])


def dynamic_stiffness(result: FRF, mode_frequency_hz=None) -> tuple[DynamicStiffness, ...]:
    """The minimum dynamic stiffness of every channel that is both output and input.

    Where the FRF came from a model (:func:`frf`) these are its :attr:`FRF.minima`, found
    between the lines on the exact response (:func:`refined_minima`). Otherwise (an FRF
    of samples only) the smallest ``|1/H|`` on the lines, which is at or above the true
    minimum: a resonance between two lines is missed by up to the drop of ``|1/H|`` from
    the nearest line to the peak. Frequencies where ``H`` is infinite or undefined (0 Hz
    with free motions) are skipped.
    """
    modes = result.mode_frequency_hz if mode_frequency_hz is None else np.asarray(
        mode_frequency_hz, float)
    if result.minima is not None:
        return tuple(dataclasses.replace(d, mode=m, mode_frequency_hz=mf)
                     for d in result.minima
                     for m, mf in [_nearest_mode(modes, d.frequency_hz)])
    out = []
    in_names = [c.name for c in result.inputs]
    for o, c in enumerate(result.outputs):
        if c.name not in in_names:
            continue
        h = result.H[o, in_names.index(c.name)]
        with np.errstate(divide="ignore", invalid="ignore"):
            kd = 1.0 / np.abs(h)
        ok = np.isfinite(kd)
        if not ok.any():
            continue
        j = int(np.flatnonzero(ok)[np.argmin(kd[ok])])
        fmin = float(result.frequency_hz[j])
        out.append(DynamicStiffness(c, float(kd[j]), fmin, *_nearest_mode(modes, fmin)))
    return tuple(out)


#: A refined minimum is located to this fraction of its frequency; ``|1/H|`` is flat at a
#: minimum, so its value is known far closer than that.
REFINE_RTOL = 1e-8
#: most steps of one refinement (Brent's method takes a golden-section step wherever the
#: parabolic ones do not converge, so REFINE_RTOL is reached in well under a hundred)
REFINE_STEPS = 200
#: golden-section fraction of a side, Brent's safeguard step
_GOLDEN_STEP = 0.5 * (3.0 - math.sqrt(5.0))


def _direct_pairs(result: FRF) -> list[tuple[int, int, Channel]]:
    ins = [c.name for c in result.inputs]
    return [(o, ins.index(c.name), c) for o, c in enumerate(result.outputs) if c.name in ins]


def _inverse_square(h: np.ndarray) -> np.ndarray:
    """``1 / |h|^2``, +inf where ``h`` is zero, infinite or undefined (no warnings)."""
    m2 = h.real ** 2 + h.imag ** 2
    out = np.full(m2.shape, np.inf)
    np.divide(1.0, m2, out=out, where=np.isfinite(m2) & (m2 > 0))
    return out


def refined_minima(result: FRF, response, extra_hz=(), bound=None
                   ) -> tuple[DynamicStiffness, ...]:
    """The minimum dynamic stiffness ``min |1/H_dd|`` (N/m) of each direct channel of
    ``result``, located between its lines on the exact response.

    ``response(f)`` gives ``H[out, in, f]`` (the channels of ``result``) at any
    frequencies ``f`` (Hz). The samples are the lines of ``result`` and ``extra_hz`` (the
    modes' frequencies, so that two resonances between the same two lines are told apart)
    within their range. Every local minimum of ``|1/H|`` over the samples is refined
    between its two neighbouring samples (at the first or last sample: between it and its
    neighbour) by Brent's method, to :data:`REFINE_RTOL` of its frequency, all of them
    together (one call of ``response`` a step). Its parabolic steps are taken in
    ``(f^2, 1/|H|^2)``, where a single mode with viscous damping is exactly a parabola.
    The lowest is the channel's minimum, never above its best sample; so the result does
    not depend on the lines as long as the samples separate the resonances. Frequencies
    where ``H`` is infinite or undefined (0 Hz with free motions) are skipped.

    ``bound(f_lo, f_hi, o, i)``, where given (:meth:`ModalReceptance.peak_bound`), is an
    upper bound of ``|H[o, i]|`` over each band: a minimum whose bracket cannot hold a
    value below its channel's best sample is not refined (it cannot be the channel's).
    """
    f = np.asarray(result.frequency_hz, float)
    h = np.asarray(result.H)
    extra = np.setdiff1d(np.asarray(extra_hz, float).ravel(), f)
    extra = extra[(extra >= f.min()) & (extra <= f.max())]
    if extra.size:
        f = np.concatenate([f, extra])
        h = np.concatenate([h, np.asarray(response(extra))], axis=2)
    order = np.argsort(f, kind="stable")
    f, h = f[order], h[:, :, order]
    pairs = _direct_pairs(result)
    # candidates: pair, bracket (a, x, b) in s = f^2 and g = 1/|H|^2 at its three points;
    # at an end of the samples x is that end (a = x or b = x)
    cand = []
    for k, (o, i, _) in enumerate(pairs):
        g = _inverse_square(h[o, i])
        ok = np.isfinite(g)
        ss, gs = f[ok] ** 2, g[ok]
        if not ss.size:
            continue
        down = np.concatenate([[True], gs[1:] <= gs[:-1]])
        up = np.concatenate([gs[:-1] <= gs[1:], [True]])
        j = np.flatnonzero(down & up)
        lo, hi = np.maximum(j - 1, 0), np.minimum(j + 1, ss.size - 1)
        cand.append((np.full(j.size, k), ss[lo], ss[j], ss[hi], gs[lo], gs[j], gs[hi]))
    if not cand:
        return ()
    pair, a, x, b, ga, gx, gb = (np.concatenate([c[m] for c in cand]) for m in range(7))
    po = np.array([p[0] for p in pairs])[pair]
    pi = np.array([p[1] for p in pairs])[pair]
    if bound is not None:  # leave out the minima that cannot be their channel's lowest
        top = np.asarray(bound(np.sqrt(a), np.sqrt(b), po, pi), float)
        low = np.zeros(top.shape)  # the least 1/|H|^2 the bracket can hold
        fin = np.isfinite(top) & (top > 0)
        low[fin] = 1.0 / top[fin] ** 2
        low[top == 0] = np.inf
        best = np.full(len(pairs), np.inf)
        np.minimum.at(best, pair, gx)
        # (the minimum holding the best sample always: the bound is only to round-off)
        keep = (low <= best[pair]) | (gx == best[pair])
        pair, a, x, b, ga, gx, gb, po, pi = (v[keep] for v in (pair, a, x, b, ga, gx, gb,
                                                                po, pi))

    def g_at(s, idx):
        return _inverse_square(np.asarray(response(np.sqrt(s)))[po[idx], pi[idx],
                                                                 np.arange(idx.size)])

    # at an end of the samples: the midpoint with the neighbour, where lower, is x
    end = np.flatnonzero(((a == x) | (b == x)) & (a < b))
    if end.size:
        mid = 0.5 * (a[end] + b[end])
        gm = g_at(mid, end)
        e = end[gm < gx[end]]
        bottom = e[a[e] == x[e]]
        top = e[b[e] == x[e]]
        ga[bottom], gb[top] = gx[bottom], gx[top]
        x[e], gx[e] = mid[gm < gx[end]], gm[gm < gx[end]]
    # Brent's method (Numerical Recipes' brent, vectorised): x the best point, w the
    # second best, v the previous w; the first step is the parabola through a, x, b
    run = np.flatnonzero((a < x) & (x < b))
    w, v, gw, gv = a.copy(), b.copy(), ga.copy(), gb.copy()
    e = b - a
    d = e.copy()  # no step yet: the first two may be parabolic
    for _ in range(REFINE_STEPS):
        tol1 = REFINE_RTOL * np.abs(x[run])
        tol2 = 2.0 * tol1
        xm = 0.5 * (a[run] + b[run])
        run = run[np.abs(x[run] - xm) > tol2 - 0.5 * (b[run] - a[run])]
        if not run.size:
            break
        tol1 = REFINE_RTOL * np.abs(x[run])
        tol2 = 2.0 * tol1
        xm = 0.5 * (a[run] + b[run])
        X, A, B = x[run], a[run], b[run]
        r = (X - w[run]) * (gx[run] - gv[run])
        q = (X - v[run]) * (gx[run] - gw[run])
        p = (X - v[run]) * q - (X - w[run]) * r
        q = 2.0 * (q - r)
        p = np.where(q > 0.0, -p, p)
        q = np.abs(q)
        e_old = e[run]
        para = (np.abs(e_old) > tol1) & (np.abs(p) < np.abs(0.5 * q * e_old)) \
            & (p > q * (A - X)) & (p < q * (B - X))
        dp = np.divide(p, q, out=np.zeros_like(p), where=para)
        close = para & (((X + dp) - A < tol2) | (B - (X + dp) < tol2))
        dp = np.where(close, np.copysign(tol1, xm - X), dp)
        eg = np.where(X >= xm, A - X, B - X)
        e[run] = np.where(para, d[run], eg)
        step = np.where(para, dp, _GOLDEN_STEP * eg)
        d[run] = step
        s = np.where(np.abs(step) >= tol1, X + step, X + np.copysign(tol1, step))
        gs = g_at(s, run)
        better = gs <= gx[run]
        # better: the bracket closes on x's far side, and s becomes x
        i = run[better]
        sb, gb_ = s[better], gs[better]
        right = sb >= x[i]
        a[i[right]], b[i[~right]] = x[i[right]], x[i[~right]]
        v[i], gv[i] = w[i], gw[i]
        w[i], gw[i] = x[i], gx[i]
        x[i], gx[i] = sb, gb_
        # worse: s bounds the bracket, and becomes w or v if it is second or third best
        i = run[~better]
        sw, gw_ = s[~better], gs[~better]
        left = sw < x[i]
        a[i[left]], b[i[~left]] = sw[left], sw[~left]
        second = (gw_ <= gw[i]) | (w[i] == x[i])
        third = ~second & ((gw_ <= gv[i]) | (v[i] == x[i]) | (v[i] == w[i]))
        j2, j3 = i[second], i[third]
        v[j2], gv[j2] = w[j2], gw[j2]
        w[j2], gw[j2] = sw[second], gw_[second]
        v[j3], gv[j3] = sw[third], gw_[third]
    modes = result.mode_frequency_hz
    out = []
    for k, (_, _, ch) in enumerate(pairs):
        mine = np.flatnonzero(pair == k)
        if not mine.size:  # no finite sample
            continue
        j = mine[int(np.argmin(gx[mine]))]
        fmin = float(np.sqrt(x[j]))
        out.append(DynamicStiffness(ch, float(np.sqrt(gx[j])), fmin,
                                    *_nearest_mode(modes, fmin)))
    return tuple(out)


__all__ = ["Channel", "DynamicStiffness", "FRF", "channel_vector", "dynamic_stiffness",
           "frequency_lines", "frf", "point_frf", "refined_minima", "static_compliance"]
