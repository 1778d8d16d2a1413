"""The DDMPC as a tactile servo for the bottle: features in, forearm tilt out. No ROS.

Wraps :class:`tactile_servo.core.bottle.ddmpc.Ddmpc` with what the node needs around the QP:

* **control rate**: the controller samples every ``sample_every``-th feature sample and holds its
  input in between (zero-order hold), so it runs at ``feature rate / sample_every``;
* **signals**: output ``y = (c - c_ref, c_dot)`` (``p = 2``) or ``y = c - c_ref`` (``p = 1``,
  chosen by the dataset), input ``u = alpha``; equilibrium ``(u^s, y^s) = (alpha_rest, 0)``;
* **history**: the last ``n`` pairs (input applied before the sample, output measured at it), the
  initial condition (8); a lost contact clears it, and the tilt returns to ``alpha_rest`` at the
  rate limit until ``n`` new samples are in;
* **online data** (beyond the paper, off by default): a sliding window of the newest closed-loop
  pairs replaces the dataset every ``online.period_s`` if its inputs are at least as exciting
  (smallest singular value of the Hankel matrix of depth ``L + 2n``) as ``online.min_excitation``
  times the offline dataset's; an optional dither keeps them exciting. Meant for a plant that
  drifts away from the data; in the bottle simulation the swapped-in closed-loop windows made the
  loop worse (README "DDMPC"), so it is off by default;
* **incremental input** (beyond the paper, ``input_form: incremental``; the paper's absolute
  input is the default): the QP's input is the change ``du_k = alpha_k - alpha_k-1``, from the
  dataset's differenced inputs, with equilibrium ``du^s = 0``. The tilt itself is then an
  integrator state the plan can hold away from ``alpha_rest``: under a persistent forcing (the
  reference trajectory of Fig. 9) the loop settles with no steady position error, which the
  absolute form's terminal constraint ``u = u^s`` forbids. Its box is the rate limit
  (``|du| <= du_max_rad``), ``r_input`` weighs ``du``, and the tilt is clipped to ``u_max_rad``.
  On the noisy bottle it drifts and drops the bottle within 1-3 s whatever its weights: the tilt
  is an integrator state the past window of ``n + 1`` changes does not contain, and 20 ms of
  noisy outputs do not pin it (docs/skin_noise.md);
* **moving equilibrium** (beyond the paper, ``equilibrium_gain`` > 0): the absolute form with
  ``u^s`` (stage cost and terminal constraint (9)) moved by the integral of the position error,
  ``u^s <- u^s + k (c - c_ref) T`` within ``equilibrium_limit_rad`` of ``alpha_rest``: the
  disturbance-estimate form of offset-free MPC. A persistent forcing shifts the equilibrium the
  loop settles at instead of leaving a steady position error; the QP's matrices do not change.
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field, replace

import numpy as np

from tactile_servo.core.bottle.ddmpc import Dataset, DatasetError, Ddmpc, DdmpcConfig, StepStatus
from tactile_servo.core.bottle.excitation import ExcitationConfig, PrbsExcitation
from tactile_servo.core.bottle.hankel import hankel
from tactile_servo.core.bottle.servo import FeatureSample, ServoOutput, TiltServo
from tactile_servo.core.config import ConfigError, check_live_change, param

__all__ = ["OnlineDataConfig", "SolverFaultConfig", "DdmpcServoConfig", "DdmpcServo",
           "input_excitation", "step_status", "check_control_rate"]


@dataclass
class OnlineDataConfig:
    enabled: bool = param(False, "replace the data by a sliding window of closed-loop data")
    period_s: float = param(1.0, "how often the window is checked and swapped in", unit="s",
                            low=0.01, high=1e4)
    min_excitation: float = param(0.5, "accept a window whose input Hankel matrix has a smallest "
                                  "singular value >= this times the offline dataset's",
                                  low=0.0, high=100.0)
    dither: ExcitationConfig = field(default_factory=ExcitationConfig)


@dataclass
class SolverFaultConfig:
    at_s: list[float] = param([], "fault injection: the solver fails from these feature stamps "
                              "on", unit="s", low=0.0)
    duration_s: float = param(0.1, "for this long each time", unit="s", low=0.0, high=3600.0)
    kind: str = param("failure", "failure: no solution; timeout: solved too late (either way "
                      "the fallback applies)", choices=("failure", "timeout"))

    def forced(self, stamp_s: float) -> StepStatus | None:
        """The fault to force at a solve stamped ``stamp_s``, if any."""
        if any(t <= stamp_s < t + self.duration_s for t in self.at_s):
            return (StepStatus.FALLBACK_SOLVER_FAILED if self.kind == "failure"
                    else StepStatus.FALLBACK_OVER_TIME_BUDGET)
        return None


@dataclass
class DdmpcServoConfig:
    reference_m: float = param(0.13, "desired contact position c_ref along the forearm",
                               unit="m", low=0.0, high=1.0, live=True)
    sample_every: int = param(2, "control every k-th feature sample (300 Hz / 2 = 150 Hz); "
                              "the dataset must be sampled at the same rate", low=1, high=100,
                              integer=True)
    order: int = param(0, "system order n, the past window's length (eq. 6); 0: the "
                          "dataset's (what its collection stated)", low=0, high=50, integer=True)
    input_form: str = param("absolute", "the QP's input: absolute (the paper's, u = alpha) or "
                            "incremental (du = alpha_k - alpha_k-1: offset-free under a "
                            "persistent forcing)", choices=("absolute", "incremental"))
    position_scale_m: float = param(0.005, "normalisation of the position output in the QP",
                                    unit="m", low=1e-6, high=1.0)
    velocity_scale_m_s: float = param(0.03, "normalisation of the velocity output in the QP",
                                      unit="m/s", low=1e-6, high=10.0)
    alpha_rest_rad: float = param(0.0, "equilibrium input u^s, also the command without contact",
                                  unit="rad", low=-1.5, high=1.5)
    equilibrium_gain: float = param(
        0.0, "offset-free (beyond the paper): u^s follows the integral of the position error, "
        "u^s += k (c - c_ref) dt, so that a persistent forcing is met by a shifted equilibrium; "
        "0: u^s = alpha_rest (the paper)", unit="rad/(m s)", low=0.0, high=1000.0, live=True)
    equilibrium_limit_rad: float = param(0.05, "|u^s - alpha_rest| at most this", unit="rad",
                                         low=0.0, high=1.0, live=True)
    ddmpc: DdmpcConfig = field(default_factory=DdmpcConfig)
    online: OnlineDataConfig = field(default_factory=OnlineDataConfig)

    def check(self):
        if self.input_form == "incremental" and self.equilibrium_gain > 0.0:
            raise ConfigError("equilibrium_gain", self.equilibrium_gain,
                              "0 with input_form incremental (already offset-free)")
    solver_faults: SolverFaultConfig = field(default_factory=SolverFaultConfig)


def step_status(step, alpha: float, data_swaps: int = 0) -> dict:
    """A control instant's QP step as ``controller/ddmpc_status`` carries it, typed (one
    writer: the node publishes it, the in-process driver records it; the solver's own status
    text goes to the node's state on /diagnostics)."""
    return {"status": step.status.value, "ok": bool(step.ok),
            "iterations": int(step.iterations), "solve_time_ms": step.solve_time_s * 1e3,
            "max_abs_sigma": float(step.max_abs_sigma),
            "slack_ratio": float(step.slack_ratio), "alpha_rad": float(alpha),
            "data_swaps": int(data_swaps)}


def check_control_rate(feature_period_s: float, sample_every: int, dataset_rate_hz: float,
                       param: str = "controller.sample_every") -> None:
    """Data sampled at another rate than the control describe another discrete-time system
    (eq. 5): DatasetError if the control rate is more than 20 % off the dataset's."""
    rate = 1.0 / (feature_period_s * sample_every)
    if abs(rate / dataset_rate_hz - 1.0) > 0.2:
        raise DatasetError(
            f"the controller runs at {rate:.1f} Hz (features every {1e3 * feature_period_s:.2f}"
            f" ms, {param} = {sample_every}) but its dataset was sampled at "
            f"{dataset_rate_hz:.1f} Hz: set {param} or dataset_file to match")


def input_excitation(u: np.ndarray, depth: int) -> float:
    """Smallest singular value of ``H_depth(u)`` divided by sqrt(columns): how persistently
    exciting ``u`` is (0 when Definition 1 fails), comparable across data lengths."""
    H = hankel(u, depth)
    return float(np.linalg.svd(H, compute_uv=False)[-1] / math.sqrt(H.shape[1]))


class DdmpcServo(TiltServo):
    """Call :meth:`update` once per feature sample; ``step`` of its output is the
    :class:`~tactile_servo.core.bottle.ddmpc.DdmpcStep` at control instants with a full history."""

    def __init__(self, dataset: Dataset, config: DdmpcServoConfig):
        self.config = config
        if config.order:  # the order is a modelling choice, not a property of the data
            dataset = replace(dataset, order=config.order)
        self.incremental = config.input_form == "incremental"
        if self.incremental and config.online.enabled:
            raise ConfigError("online.enabled", True, "false with input_form incremental")
        self.p = dataset.y.shape[1]
        self.y_scale = np.array([config.position_scale_m, config.velocity_scale_m_s][:self.p])
        self.u_s = np.array([config.alpha_rest_rad])
        self._offline = dataset
        self.mpc = self._controller(dataset)
        self.n = self.mpc.n
        depth = config.ddmpc.horizon + 2 * self.n
        self._window_length = min(config.ddmpc.data_length, len(dataset.u))
        # the offline data's excitation, the bar a window must clear (an SVD: only if used)
        self._reference_excitation = input_excitation(
            dataset.u[-self._window_length:], depth) if config.online.enabled else 0.0
        self.reset()

    def data_summary(self) -> str:
        """What the controller was built from, in one line: the offline dataset and the part
        of it the Hankel matrices hold (the newest N samples, eq. 6)."""
        d = self._offline
        form = (f" (of the inputs differenced, where the tilt adds a state: n = {self.mpc.n})"
                if self.incremental else "")
        return (f"{len(d.u)} samples at {d.rate_hz:.1f} Hz, the newest N = {self.mpc.N} in the "
                f"Hankel matrices{form}; n = {d.order}, p = {d.y.shape[1]}, "
                f"eps_bar = [{', '.join(f'{e:.3g}' for e in d.eps_bar)}]; {d.source}")

    def reset(self) -> None:
        cfg = self.config
        if self.mpc.dataset is not self._offline:  # online data had replaced it
            self.mpc = self._controller(self._offline)
        self.mpc.reset()
        self._history: deque = deque(maxlen=self.n)  # (u applied before, y measured)
        self._count = 0
        self.alpha = cfg.alpha_rest_rad
        self._applied = cfg.alpha_rest_rad  # the input in force before this instant
        self._delta = 0.0  # the change that put it in force (the incremental form's input)
        self._window: deque = deque(maxlen=self._window_length)
        self._dither = PrbsExcitation(cfg.online.dither)
        self._instants = 0
        self.swaps = 0
        self._rate_checked = False
        self._set_equilibrium(cfg.alpha_rest_rad)

    def _set_equilibrium(self, u_s: float) -> None:
        self.u_s = np.array([u_s])
        if not self.incremental:
            self.mpc.set_equilibrium_input(u_s)

    def retune(self, config: DdmpcServoConfig) -> None:
        """A new reference or equilibrium rule (the live parameters of
        :class:`DdmpcServoConfig`), used from the next control instant on; ConfigError if a
        structural one (the QP's weights, the order, the rate) differs."""
        self.config = check_live_change(self.config, config)

    def interrupt(self) -> None:
        """After a gap: the past window (the initial condition) and the plans made from it are
        dropped; the command holds until ``n`` new samples are in, then the QP starts from it."""
        self._history.clear()
        self.mpc.clear_plan()
        self._applied, self._delta = self.alpha, 0.0
        self.mpc.set_last_input(self._qp_input())

    def _controller(self, dataset: Dataset) -> Ddmpc:
        if not self.incremental:
            return Ddmpc(dataset, self.config.ddmpc, self.u_s, np.zeros(self.p), self.y_scale)
        # (du_k-1, y_k) pairs: the input before each output, differenced
        du = np.diff(dataset.u, axis=0)
        # the tilt is one more state (an integrator): the order grows by one
        data = Dataset(du, dataset.y[1:], dataset.rate_hz, dataset.order + 1, dataset.eps_bar,
                       dataset.source + " (inputs differenced)")
        c = self.config.ddmpc
        # box on du: the rate limit; the change of du is then bounded by twice that anyway
        cfg = replace(c, u_max_rad=c.du_max_rad, du_max_rad=2.0 * c.du_max_rad)
        return Ddmpc(data, cfg, np.zeros(1), np.zeros(self.p), self.y_scale)

    def _qp_input(self) -> float:
        """What the QP calls the input in force: the tilt, or its last change."""
        return self._delta if self.incremental else self._applied

    @property
    def rate_hz(self) -> float:
        return self.mpc.dataset.rate_hz

    def update(self, sample: FeatureSample) -> ServoOutput:
        cfg = self.config
        if not self._rate_checked and self._count and not sample.after_gap and sample.dt_s > 0:
            self._check_rate(sample.dt_s)
        sampled = self._count % cfg.sample_every == 0
        self._count += 1
        if not sampled:
            return ServoOutput(self.alpha, False, None)
        f = sample.features
        y = np.array([f.position_m - cfg.reference_m, f.velocity_m_s])[:self.p]
        if not (f.in_contact and np.all(np.isfinite(y))):
            # the initial condition is gone: so is every input planned from it
            self._history.clear()
            self.mpc.clear_plan()
            du = cfg.ddmpc.du_max_rad
            self._hold(self.alpha + float(np.clip(cfg.alpha_rest_rad - self.alpha, -du, du)))
            self.mpc.set_last_input(self._qp_input())  # the next plan's limits start here
            return ServoOutput(self.alpha, True, None)
        self._history.append((self._qp_input(), y))
        if cfg.equilibrium_gain > 0.0 and not self.incremental:
            lim = cfg.equilibrium_limit_rad
            # the integral of the position error over this control period
            shift = (self.u_s[0] - cfg.alpha_rest_rad
                     + cfg.equilibrium_gain * (f.position_m - cfg.reference_m) / self.rate_hz)
            self._set_equilibrium(cfg.alpha_rest_rad + float(np.clip(shift, -lim, lim)))
        if cfg.online.enabled:
            self._window.append((self._applied, y))
        self._maybe_swap()
        if len(self._history) < self.n:
            self._hold(self.alpha)
            return ServoOutput(self.alpha, True, None, self.swaps)
        u_past = np.array([h[0] for h in self._history])
        y_past = np.array([h[1] for h in self._history])
        step = self.mpc.step(u_past, y_past, cfg.solver_faults.forced(f.stamp_s))
        if self.incremental:
            lim = cfg.ddmpc.u_max_rad
            alpha = float(np.clip(self.alpha + step.u[0], -lim, lim))
        else:
            alpha = float(step.u[0])
        if cfg.online.enabled and cfg.online.dither.amplitude_rad > 0:
            alpha = self._dithered(alpha)
        self._hold(alpha)
        return ServoOutput(alpha, True, step, self.swaps, "" if step.ok else step.status.value)

    def status_values(self, out: ServoOutput) -> dict | None:
        """The status of a control instant with a QP step (:func:`step_status`)."""
        return None if out.step is None else step_status(out.step, out.alpha, out.data_swaps)

    def _hold(self, alpha: float) -> None:
        """``alpha`` is the input from now until the next control instant."""
        self._delta = alpha - self._applied
        self.alpha = self._applied = alpha

    def _check_rate(self, feature_period_s: float) -> None:
        """Data sampled at another rate than the control describe another discrete-time system
        (eq. 5): refuse them, once, from the first regular feature period."""
        self._rate_checked = True
        check_control_rate(feature_period_s, self.config.sample_every, self._offline.rate_hz)

    def _dithered(self, alpha: float) -> float:
        d = self._dither.value(self._instants / self.rate_hz)
        lim = self.config.ddmpc.u_max_rad
        alpha = float(np.clip(alpha + d, -lim, lim))
        self.mpc.set_last_input(alpha)
        return alpha

    def _maybe_swap(self) -> None:
        """Online data: every ``online.period_s``, swap in the window if it is exciting enough."""
        cfg = self.config.online
        self._instants += 1
        every = max(1, int(round(cfg.period_s * self.rate_hz)))
        if not cfg.enabled or self._instants % every or len(self._window) < self._window.maxlen:
            return
        u = np.array([w[0] for w in self._window])[:, None]
        y = np.array([w[1] for w in self._window])
        depth = self.config.ddmpc.horizon + 2 * self.n
        if input_excitation(u, depth) < cfg.min_excitation * self._reference_excitation:
            return
        old = self.mpc
        data = Dataset(u, y, old.dataset.rate_hz, self.n, old.dataset.eps_bar,
                       f"online window ending at control instant {self._instants}")
        self.mpc = self._controller(data)
        self.mpc.take_over_from(old)
        self.swaps += 1
