r"""Tactile skin taxel errors: each marker taxel a piezoresistive element read through a divider and an ADC.

A taxel compressed by :math:`d` [m] (the marker sensor's depth) is read, per simulation step, as

1. **hysteresis**: a play operator of width :math:`h` on :math:`d` (the reading lags reversals by up to
   :math:`h/2`; loading and unloading curves :math:`h` apart);
2. **the element and the divider**: conductance :math:`1 + d/d_0`, so that the divider gives
   :math:`v = \rho (1 + u) / (\rho (1 + u) + 1)`, :math:`u = d / d_0`, :math:`\rho = R_{ref}/R_0` (a saturating
   curve, as force-sensing resistors have);
3. **crosstalk**: each taxel reads ``crosstalk`` of each grid neighbour's :math:`v` (and loses as much of its own);
4. **noise and drift**: :math:`\mathcal N(0, \sigma_n)` plus an offset random walk of :math:`\sigma_d\sqrt{t}`
   since the trial's tare [LSB];
5. **the ADC**: :math:`2^{bits} - 1` codes over the supply.

The pipeline decodes each code with the nominal curve (2. inverted: :math:`u = v / (\rho (1 - v)) - 1`) and tares
it: the first reading of a trial (the skin at rest, the gripper open) is taken to be the skin's nominal rest
compression, and its offset is subtracted from every later reading. That is the calibration a lab makes; it knows
neither the hysteresis, the crosstalk's load dependence, the noise nor the drift.
``scale`` multiplies the hysteresis, crosstalk, noise and drift, and the ADC's step (0: the exact reading).
"""

from __future__ import annotations

import numpy as np

from isot_cli.config.sensing import TaxelErrors


def neighbour_matrix(positions: np.ndarray) -> np.ndarray:
    """(n, n) 0/1: the grid neighbours (at the smallest spacing) of taxels at ``positions`` (n, 2) [m]."""
    gaps = np.linalg.norm(positions[:, None] - positions[None], axis=-1)
    if not np.any(gaps > 1e-12):
        return np.zeros_like(gaps)  # a single taxel
    spacing = np.min(gaps[gaps > 1e-12])
    return ((gaps > 1e-12) & (gaps < 1.2 * spacing)).astype(float)  # not the diagonal ones


class TaxelErrorModel:
    """The read-out of the pads' marker taxels (pads, n), with the state of their hysteresis and drift."""

    def __init__(self, spec: TaxelErrors, positions: np.ndarray, rest: np.ndarray, rng: np.random.Generator):
        """``positions``: the taxels' (n, 2) positions on the plate [m] (for the neighbours); ``rest``: the skin's
        nominal rest compressions (pads, n) [m] (for the tare)."""
        self.spec, self.rng, self.rest = spec, rng, rest
        self.levels = 2**spec.adc_bits - 1
        neighbours = neighbour_matrix(positions)
        c = spec.crosstalk * spec.scale
        self.mixing = (np.eye(len(positions)) * (1.0 - c * neighbours.sum(axis=1))[:, None] + c * neighbours).T
        # the error magnitudes at this scale: half the play [m], the noise SD and drift SD per sqrt(s) [LSB]
        self.half_play = 0.5 * spec.hysteresis * spec.scale
        self.noise_sd = spec.noise_lsb * spec.scale
        self.drift_sd = spec.drift_lsb * spec.scale
        self.play: np.ndarray | None = None  # the hysteresis operator's output (pads, n) [m]
        self.drift = np.zeros_like(rest)  # (pads, n) [LSB] since the tare
        self.time: float | None = None  # of the last reading; None before the tare [s]
        self.tare = np.zeros_like(rest)  # the decoded rest reading less the nominal rest (pads, n) [m]

    def voltage(self, d: np.ndarray) -> np.ndarray:
        """The divider's output over the supply [-] at compression ``d`` [m]."""
        g = self.spec.divider_ratio * (1.0 + np.maximum(d, 0.0) / self.spec.compression_scale)
        return g / (g + 1.0)

    def decode(self, v: np.ndarray) -> np.ndarray:
        """The nominal curve's compression [m] of an output ``v`` [-]."""
        v = np.clip(v, 0.0, 1.0 - 1e-9)
        return self.spec.compression_scale * np.maximum(v / (self.spec.divider_ratio * (1.0 - v)) - 1.0, 0.0)

    def _hysteresis(self, d: np.ndarray, state: np.ndarray | None) -> np.ndarray:
        start = d if state is None else state
        return np.clip(start, d - self.half_play, d + self.half_play)

    def _adc(self, v: np.ndarray, drift: np.ndarray) -> np.ndarray:
        noisy = v + (self.rng.normal(0.0, self.noise_sd, v.shape) + drift) / self.levels
        if self.spec.scale == 0:
            return noisy
        step = self.spec.scale / self.levels
        return np.clip(np.round(noisy / step) * step, 0.0, 1.0)

    def _decoded(self, play: np.ndarray, drift: np.ndarray) -> np.ndarray:
        return self.decode(self._adc(self.voltage(play) @ self.mixing, drift))

    def read(self, depths: np.ndarray, t: float) -> np.ndarray:
        """The tared compressions (pads, n) [m] of the true ones at time ``t`` [s] (the first reading tares; a
        delayed sensor's zeros before its history fills are passed through, not read)."""
        if not np.any(depths > 0):
            return depths
        first = self.time is None
        dt = 0.0 if self.time is None else max(t - self.time, 0.0)
        self.time = t
        self.drift = self.drift + self.rng.normal(0.0, self.drift_sd * np.sqrt(dt), depths.shape)
        self.play = self._hysteresis(depths, self.play)
        decoded = self._decoded(self.play, self.drift)
        if first:
            self.tare = self._rest_reading(self.play) - self.rest
        return decoded - self.tare

    def _rest_reading(self, rest: np.ndarray) -> np.ndarray:
        """The tare's reading of a skin at rest: the mean of ``tare_samples`` readings."""
        samples = np.broadcast_to(rest, (self.spec.tare_samples, *rest.shape))
        return self._decoded(samples, np.zeros(samples.shape)).mean(axis=0)

    def read_loaded(self, depths: np.ndarray, elapsed: float) -> np.ndarray:
        """One tared reading (rows, pads, n) of compressions reached by loading from the rest over ``elapsed`` [s]
        since the tare: the hysteresis on its loading branch, the drift accumulated (for the training set)."""
        rest = np.broadcast_to(self.rest, depths.shape)
        tare = self._rest_reading(self.rest) - self.rest
        play = self._hysteresis(depths, rest)
        drift = self.rng.normal(0.0, self.drift_sd * np.sqrt(elapsed), depths.shape)
        return self._decoded(play, drift) - tare
