"""How usable the tactile velocity is (paper 000, section II-C, Fig. 4): the noise in the measured
velocity of a run against its ground truth, raw and after the features' FIR (no ROS)."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from tactile_servo.analysis.bottle import BottleSeries
from tactile_servo.core.bottle.velocity import fir_lowpass

__all__ = ["VelocityNoise", "velocity_noise"]


@dataclass(frozen=True)
class VelocityNoise:
    """How usable the tactile velocity is (paper 000, section II-C, Fig. 4), over the samples in
    contact: RMS of the true velocity; RMS error of the raw first difference, eq. (2); RMS of
    the noise that passes the FIR (the filtered measured velocity minus the same filter applied
    to the true velocity, so that the filter's delay is not counted)."""

    samples: int
    true_rms_m_s: float
    raw_error_rms_m_s: float
    fir_noise_rms_m_s: float
    # the samples, for a Fig. 4-like plot: feature stamps [s] and velocities [m/s]
    t: np.ndarray = field(repr=False)
    v_true: np.ndarray = field(repr=False)
    v_raw: np.ndarray = field(repr=False)
    v_fir: np.ndarray = field(repr=False)

    @property
    def raw_ratio(self) -> float:
        return self.raw_error_rms_m_s / self.true_rms_m_s

    @property
    def fir_ratio(self) -> float:
        return self.fir_noise_rms_m_s / self.true_rms_m_s


def velocity_noise(s: BottleSeries, fir_order: int = 31, cutoff_hz: float = 10.0,
                   rate_hz: float = 300.0, start_s: float = 1.0) -> VelocityNoise:
    """:class:`VelocityNoise` of a run: raw differences of the measured contact position at its
    stamps, the true velocity interpolated to their midpoints, both through the same causal FIR
    (:func:`~tactile_servo.core.bottle.velocity.fir_lowpass`, the features' filter); stretches in
    contact only, each from ``fir_order`` samples after it starts and after ``start_s``."""
    taps = fir_lowpass(fir_order, cutoff_hz, rate_hz)
    keep = s.in_contact & np.isfinite(s.c_meas)
    t_all, c_all = s.t_features, s.c_meas
    ts, vt, vr, vf = [], [], [], []
    edges = np.flatnonzero(np.diff(np.concatenate([[0], keep.astype(int), [0]])))
    for a, b in zip(edges[::2], edges[1::2]):  # each stretch in contact: [a, b)
        t, c = t_all[a:b], c_all[a:b]
        if len(t) < fir_order + 2 or np.any(np.diff(t) <= 0.0):  # too short, or stamps unsound
            continue
        raw = np.diff(c) / np.diff(t)
        mid = 0.5 * (t[1:] + t[:-1])
        true = np.interp(mid, s.t_truth, s.v_true)
        fir_raw = np.convolve(raw, taps)[:len(raw)]
        fir_true = np.convolve(true, taps)[:len(true)]
        use = (np.arange(len(raw)) >= fir_order) & (mid >= start_s)
        if not use.any():  # all of it before start_s (a bag cut short)
            continue
        ts.append(mid[use]); vt.append(true[use]); vr.append(raw[use])
        vf.append(np.stack([fir_raw[use], fir_true[use]]))
    if not ts:
        raise ValueError("no stretch in contact long enough for the filter")
    t, true, raw = np.concatenate(ts), np.concatenate(vt), np.concatenate(vr)
    fir_raw, fir_true = np.concatenate(vf, axis=1)

    def rms(x):
        return float(np.sqrt(np.mean(np.square(x))))

    return VelocityNoise(len(t), rms(true), rms(raw - true), rms(fir_raw - fir_true), t, true,
                         raw, fir_raw)
