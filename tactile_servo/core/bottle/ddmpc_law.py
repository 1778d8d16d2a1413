"""What a DDMPC has learned (paper 000, eq. 6-9), as numbers: its law, its predictor, its modes.

The QP of :class:`~tactile_servo.core.bottle.ddmpc.Ddmpc` has a quadratic cost and, besides the
input limits ``U``, only equality constraints whose right-hand side is the past window and the
equilibrium. While no input limit is active its first input is therefore a **linear law** of the
past samples,

.. math:: u_{t+1} = \\sum_{j} K^u_j u_{t-n+1+j} + \\sum_j K^y_j \\tilde y_{t-n+1+j} + k_0,

found here from the QP's KKT system (:func:`unconstrained_law`). Its transfer function from the
outputs to the input says where the measurement noise reaches the command
(:meth:`LinearLaw.frequency_response`, :meth:`LinearLaw.band_gain`).

The **predictor** is the QP's model without its cost: the regularised ``h`` (``lambda_h eps_bar
||h||^2`` and the past samples' slack ``lambda_sigma ||sigma||^2``) that reproduces a past window
and a future input sequence, and the outputs it predicts (:func:`predicted_response`). A
predictor whose response to an input step contradicts the plant's has learned something else:
closed-loop data, for instance, teach the collector's law (the input and the outputs move
together because one is computed from the other).

The **closed-loop modes** combine the law with a plant fitted to a run (:func:`fit_arx`: least
squares, the inputs in force before each output), :func:`closed_loop_modes`.

Where the **weights** act: :func:`weight_sensitivity`, how much the law moves when one weight
is multiplied by ten (a weight that moves nothing is a finding: its term is out of scale with
the others, or the constraints decide what it would).
No ROS, no simulation.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from tactile_servo.core.bottle.ddmpc import Ddmpc

__all__ = ["LinearLaw", "unconstrained_law", "predicted_response", "ArxModel", "fit_arx",
           "Mode", "closed_loop_modes", "WEIGHTS", "with_weight", "law_change",
           "weight_sensitivity"]


@dataclass(frozen=True)
class LinearLaw:
    """``u_next = input_gains @ u_past.ravel() + output_gains @ y_past.ravel() + offset`` with the
    past window oldest first, each row ``(m,)`` or ``(p,)`` per sample (the
    :meth:`Ddmpc.step` convention: ``u_past[j]`` is the input in force before ``y_past[j]``).
    Inputs and outputs in their own units."""

    input_gains: np.ndarray  # (m, n m)
    output_gains: np.ndarray  # (m, n p)
    offset: np.ndarray  # (m,)
    rate_hz: float

    @property
    def n(self) -> int:
        return self.output_gains.shape[1] // self.p

    @property
    def m(self) -> int:
        return self.offset.shape[0]

    @property
    def p(self) -> int:
        return self.output_gains.shape[1] * self.m // self.input_gains.shape[1]

    def __call__(self, u_past: np.ndarray, y_past: np.ndarray) -> np.ndarray:
        return (self.input_gains @ np.ravel(u_past) + self.output_gains @ np.ravel(y_past)
                + self.offset)

    def frequency_response(self, frequencies_hz: np.ndarray) -> np.ndarray:
        """(F, m, p) complex: the input's response to each output channel at each frequency,
        ``(z I - A(z))^-1 B(z)`` with ``A``, ``B`` the gains on the samples ``z^-i`` back."""
        n, m, p = self.n, self.m, self.p
        ku = self.input_gains.reshape(m, n, m)
        ky = self.output_gains.reshape(m, n, p)
        out = []
        for f in np.atleast_1d(frequencies_hz):
            z = np.exp(2j * math.pi * f / self.rate_hz)
            back = z ** -(n - 1 - np.arange(n))  # sample j of the window is n - 1 - j back
            a = np.einsum("inj,n->ij", ku, back)
            b = np.einsum("inj,n->ij", ky, back)
            out.append(np.linalg.solve(z * np.eye(m) - a, b))
        return np.array(out)

    def band_gain(self, low_hz: float, high_hz: float, points: int = 41) -> np.ndarray:
        """(m, p): the RMS over ``[low, high]`` Hz of the gain from each output to each input
        (rad per m, rad per m/s): how much of the outputs' noise in that band reaches the
        command."""
        f = np.linspace(low_hz, high_hz, points)
        return np.sqrt(np.mean(np.abs(self.frequency_response(f)) ** 2, axis=0))


def _kkt(P: np.ndarray, A: np.ndarray) -> np.ndarray:
    """The KKT matrix of ``min 1/2 z'Pz + g'z`` s.t. ``A z = b``."""
    e = A.shape[0]
    return np.block([[P, A.T], [A, np.zeros((e, e))]])


def _kkt_solution_maps(mpc: Ddmpc) -> tuple[np.ndarray, np.ndarray]:
    """(S_g, S_b): the equality-constrained minimiser of ``1/2 z'Pz + g'z`` s.t. ``A z = b`` is
    ``S_g g + S_b b``."""
    P, A = mpc.P, mpc.A
    c, e = P.shape[0], A.shape[0]
    kkt = _kkt(P, A)
    # an LU solve: the system is badly conditioned (1e17 on the bottle's data: lambda_sigma
    # against lambda_h), and a pseudo-inverse's cut-off would drop directions the QP keeps
    inverse = np.linalg.solve(kkt, np.eye(c + e))
    return -inverse[:c, :c], inverse[:c, c:]


def unconstrained_law(mpc: Ddmpc) -> LinearLaw:
    """The DDMPC's first input as a linear law of its past window, all input limits ignored
    (equal to :meth:`Ddmpc.step` wherever none is active)."""
    n, m, p = mpc.n, mpc.m, mpc.p
    s_g, s_b = _kkt_solution_maps(mpc)
    first = mpc.first_input(np.eye(mpc.cols)).reshape(m, mpc.cols)  # (m, c): z -> u_0 in rad
    # g = g0 + init_gain (y_past / y_scale); b = [u_past / u_scale; u^s / u_scale tiled]
    output_gains = first @ s_g @ mpc._init_gain / np.tile(mpc.y_scale, n)
    input_gains = first @ s_b[:, :n * m] / mpc.u_scale
    offset = first @ (s_g @ mpc.g0 + s_b[:, n * m:] @ mpc.b[n * m:])
    return LinearLaw(input_gains, output_gains, offset, mpc.dataset.rate_hz)


def predicted_response(mpc: Ddmpc, u_future: np.ndarray, u_past: np.ndarray | None = None,
                       y_past: np.ndarray | None = None) -> np.ndarray:
    """(L, p): the outputs the DDMPC's data predict for the inputs ``u_future`` (L, m) after the
    past window (``u_past`` (n, m), ``y_past`` (n, p); rest at zero if not given), with the
    QP's regularisation: ``min lambda_h eps_bar ||z||^2 + lambda_sigma ||Y_past z - y_past||^2``
    subject to ``H_u z = u``. Units as the data's."""
    n, m, p, L = mpc.n, mpc.m, mpc.p, mpc.L
    u_past = np.zeros((n, m)) if u_past is None else np.asarray(u_past, float).reshape(n, m)
    y_past = np.zeros((n, p)) if y_past is None else np.asarray(y_past, float).reshape(n, p)
    u_future = np.asarray(u_future, dtype=float).reshape(L, m)
    cfg = mpc.config
    y_rows = mpc.Hy[:n * p]
    P = 2.0 * cfg.lambda_h * mpc.eps_bar * np.eye(mpc.cols) + \
        2.0 * cfg.lambda_sigma * y_rows.T @ y_rows
    g = -2.0 * cfg.lambda_sigma * y_rows.T @ (y_past / mpc.y_scale).ravel()
    b = np.concatenate([u_past.ravel(), u_future.ravel()]) / mpc.u_scale
    z = np.linalg.solve(_kkt(P, mpc.Hu), np.concatenate([-g, b]))[:mpc.cols]
    return (mpc.Hy[n * p:] @ z).reshape(L, p) * mpc.y_scale


@dataclass(frozen=True)
class ArxModel:
    """``y_t = sum_i A_i y_t-i (i = 1..na) + sum_i B_i u_t-i (i = 0..nb-1)``, ``u_t`` the input in
    force before ``y_t``: a plant fitted by least squares; ``residual_std`` per output."""

    output_coefficients: np.ndarray  # (na, p, p)
    input_coefficients: np.ndarray  # (nb, p, m)
    residual_std: np.ndarray  # (p,)
    fit: np.ndarray  # (p,) 1 - residual variance / output variance (one step ahead)


def fit_arx(u: np.ndarray, y: np.ndarray, na: int = 6, nb: int = 6) -> ArxModel:
    """The least-squares ARX plant of ``u`` (N, m) and ``y`` (N, p)."""
    u = np.asarray(u, dtype=float).reshape(len(u), -1)
    y = np.asarray(y, dtype=float).reshape(len(y), -1)
    start = max(na, nb - 1)
    rows = range(start, len(y))
    X = np.array([np.concatenate([y[t - na:t][::-1].ravel(), u[t - nb + 1:t + 1][::-1].ravel()])
                  for t in rows])
    Y = y[start:]
    theta, *_ = np.linalg.lstsq(X, Y, rcond=None)  # (na p + nb m, p)
    p, m = y.shape[1], u.shape[1]
    a = theta[:na * p].T.reshape(p, na, p).transpose(1, 0, 2)
    b = theta[na * p:].T.reshape(p, nb, m).transpose(1, 0, 2)
    residual = Y - X @ theta
    spread = Y.var(axis=0)
    if not np.all(spread > 0):
        raise ValueError("fit_arx: an output is constant over the run; nothing to fit")
    return ArxModel(a, b, residual.std(axis=0), 1.0 - residual.var(axis=0) / spread)


@dataclass(frozen=True)
class Mode:
    frequency_hz: float
    damping: float  # 1 critically damped, 0 undamped, < 0 growing
    magnitude: float  # |z| of the discrete pole


def closed_loop_modes(law: LinearLaw, plant: ArxModel,
                      velocity_taps: np.ndarray | None = None) -> list[Mode]:
    """The discrete poles of ``plant`` under ``law`` (applied while no limit is active), as
    continuous modes, the least damped first.

    Without ``velocity_taps`` the plant's outputs are the law's. With them the plant's outputs
    are the positions alone (one per (position, velocity) pair of the law), and each velocity
    the law reads is the features' FIR of the position's first differences (eq. 2 through the
    taps, times the rate): a plant fitted to noise-free positions, with the known filter, is
    not biased by the measurement noise that closed-loop data feed back into the input. The
    state stacks the plant's past outputs and inputs and the law's window."""
    na, q, _ = plant.output_coefficients.shape  # q plant outputs
    nb, _, m = plant.input_coefficients.shape
    n, p = law.n, law.p
    taps = None if velocity_taps is None else np.asarray(velocity_taps, dtype=float)
    if taps is None and q != p:
        raise ValueError(f"the plant has {q} outputs, the law reads {p}: give velocity_taps")
    if taps is not None and 2 * q != p:
        raise ValueError(f"the plant's {q} positions cannot give the law's {p} outputs")
    reach = n + (0 if taps is None else len(taps))  # the oldest output sample the law needs
    ly, lu = max(na, reach), max(nb, n)  # outputs y_t..y_t-ly+1, inputs u_t+1..u_t-lu+2
    size = ly * q + lu * m
    # x_t = [y_t, ..., y_t-ly+1, u_t+1, ..., u_t-lu+2]; u_t+1 is the law's answer to y_t
    newest = np.zeros((q, size))  # y_t+1 = sum A_i y_t+1-i + sum B_i u_t+1-i
    for i in range(na):
        newest[:, i * q:(i + 1) * q] += plant.output_coefficients[i]
    for i in range(nb):
        newest[:, ly * q + i * m: ly * q + (i + 1) * m] += plant.input_coefficients[i]

    def plant_output(back: int) -> np.ndarray:
        """y_t+1-back as rows over the state."""
        if back == 0:
            return newest
        rows = np.zeros((q, size))
        rows[:, (back - 1) * q:back * q] = np.eye(q)
        return rows

    def law_output(back: int) -> np.ndarray:
        """The law's outputs at y_t+1-back as rows over the state."""
        if taps is None:
            return plant_output(back)
        rows = np.zeros((p, size))
        for k, tap in enumerate(taps):
            difference = plant_output(back + k) - plant_output(back + k + 1)
            rows[1::2] += tap * law.rate_hz * difference
        rows[0::2] = plant_output(back)
        return rows

    ky, ku = law.output_gains.reshape(m, n, p), law.input_gains.reshape(m, n, m)
    M = np.zeros((size, size))
    M[:q] = newest
    for i in range(1, ly):  # the outputs shift
        M[i * q:(i + 1) * q, (i - 1) * q:i * q] = np.eye(q)
    for j in range(n):  # u_t+2 = law(window ending at y_t+1, u_t+1)
        back = n - 1 - j
        M[ly * q:ly * q + m] += ky[:, j, :] @ law_output(back)
        M[ly * q:ly * q + m, ly * q + back * m: ly * q + (back + 1) * m] += ku[:, j, :]
    for i in range(1, lu):  # the inputs shift
        M[ly * q + i * m: ly * q + (i + 1) * m, ly * q + (i - 1) * m: ly * q + i * m] = np.eye(m)
    modes = []
    for z in np.linalg.eigvals(M):
        if abs(z) < 1e-9:
            continue
        s = np.log(complex(z)) * law.rate_hz
        if s.imag < -1e-12:  # one of each conjugate pair
            continue
        # z = 1 (an integrator) is marginal: damping 0, not 1
        modes.append(Mode(abs(s.imag) / (2 * math.pi), -s.real / abs(s) if abs(s) > 1e-9 else 0.0,
                          float(abs(z))))
    return sorted(modes, key=lambda mode: mode.damping)


# the weights of the cost (6) a user tunes, as DdmpcConfig names them
WEIGHTS = ("q_position", "q_velocity", "r_input", "r_input_change", "lambda_h", "lambda_sigma")


def _gains(law: LinearLaw) -> np.ndarray:
    return np.concatenate([law.input_gains.ravel(), law.output_gains.ravel()])


def with_weight(mpc: Ddmpc, name: str, value: float) -> Ddmpc:
    """The same QP (data, equilibrium, scales) with one weight of its cost set to ``value``."""
    return Ddmpc(mpc.dataset, replace(mpc.config, **{name: value}), mpc.u_s,
                 mpc.y_s * mpc.y_scale, mpc.y_scale)


def law_change(mpc: Ddmpc, name: str, value: float, factor: float = 10.0) -> float:
    """The law's relative change (Frobenius norm of the gains' change over the gains') when
    weight ``name`` goes from ``value`` to ``factor`` times it."""
    a = _gains(unconstrained_law(with_weight(mpc, name, value)))
    b = _gains(unconstrained_law(with_weight(mpc, name, value * factor)))
    return float(np.linalg.norm(b - a) / np.linalg.norm(a))


def weight_sensitivity(mpc: Ddmpc, factor: float = 10.0, band_hz: tuple[float, float] = (3.0, 8.0)
                       ) -> dict[str, dict]:
    """What each weight does to the law: the QP rebuilt with that weight times ``factor``, the
    law's relative change (:func:`law_change`) and the change of its gain from the outputs to
    the input in ``band_hz`` (ratio, per output). A weight at 0 is left out (``factor`` cannot
    move it): ``{"off": True}``."""
    base = unconstrained_law(mpc)
    base_gains = _gains(base)
    base_band = base.band_gain(*band_hz)
    out = {}
    for name in WEIGHTS:
        value = getattr(mpc.config, name)
        if value == 0.0:
            out[name] = {"off": True}
            continue
        law = unconstrained_law(with_weight(mpc, name, value * factor))
        out[name] = {"off": False, "value": value,
                     "law_change": float(np.linalg.norm(_gains(law) - base_gains)
                                         / np.linalg.norm(base_gains)),
                     "band_gain_ratio": (law.band_gain(*band_hz)
                                         / np.where(base_band > 0, base_band, 1.0)).tolist()}
    return out
