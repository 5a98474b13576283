"""What a craft measures: a cabin accelerometer, a travel sensor on the strut, a pressure sensor in the pontoon.

The LQR of eqs (14)-(18) feeds back the whole state [zs', zu', zs, zu, w], the wave elevation under
the pontoon and the absolute heave of cabin and pontoon among it. No craft measures those. It carries

``acc``
    a vertical accelerometer on the cabin: zs'' (the paper's first output, eq 4), plus a bias and
    white noise of density `acc_noise`;
``travel``
    a travel sensor on the suspension strut (draw-wire or magnetostrictive): zs - zu, the paper's
    second output;
``deflection``
    a gauge-pressure sensor in the pontoon. Through the gas spring (eqs 5-13) the pressure is a
    function of the compression x; read through its slope dp/dx at the static equilibrium it gives the
    pontoon's dynamic deflection zu - w (the paper's third output) with the noise
    `pressure_noise / (dp/dx)`.

So the sensors measure y = C x of eq (4), each sampled at the controller's period T. The defaults are
stated classes of sensor (docs/control.md "Sensors"):

- accelerometer: the Analog Devices ADXL357 class (a ±10 g MEMS part with the range a planing
  craft's slams need): noise density 80 µg/√Hz (its data sheet). Its 0 g offset drifts by up to
  0.75 mg/°C: `acc_bias` is that offset after calibration (default 0), `acc_bias_walk` the random walk
  the estimator allows it (default: 7.5 mg in an hour, 10 °C of drift).
- travel: 0.1 mm RMS per sample, the noise floor of a 1 m draw-wire sensor read by a 14-bit converter
  (quantisation 61 µm, 18 µm RMS) with its wiper noise;
- pressure: 20 Pa RMS per sample, 0.02 % of a 1 bar piezoresistive gauge-pressure transmitter's range;
  on the paper's pontoon (dp/dx = 1.11e5 Pa/m at the equilibrium under the quarter vessel's weight)
  0.18 mm of deflection.

The accelerometer's discrete noise is its density times the square root of the noise bandwidth, taken
as the Nyquist frequency 1 / (2 T) (an anti-aliasing filter at Nyquist): at T = 10 ms,
80 µg/√Hz x √(50 Hz) = 0.57 mg = 5.5e-3 m/s² RMS.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .params import NONNEGATIVE, G, Interval, InvalidValue, Validated, VesselParams, param
from .plant import check_force_at

__all__ = ["SENSORS", "FILTER_DESIGN", "SensorParams", "Measurement", "measurement", "vessel_measurement",
           "full_state_measurement", "SensorNoise", "PAPER_DP_DX"]  # fmt: skip

SENSORS = ("acc", "travel", "deflection")
"""The signals the craft's sensors give, in the order of y = C x (eq 4's outputs)."""

PAPER_DP_DX = 1.111e5
"""dp/dx [Pa/m] of the paper's pontoon (GasSpring's defaults, calibrated to kp = 16000 N/m) at the static
equilibrium under the quarter vessel's weight: what turns the pressure sensor's noise into metres (a test
recomputes it from `wavecat.gasspring`)."""

FILTER_DESIGN = ("acc_noise", "acc_bias_walk", "travel_noise", "pressure_noise", "dp_dx")
"""The fields of `SensorParams` a Kalman filter is designed from (the sensors' noise as the filter assumes it; the
true bias and the latency are the craft's, not the filter's)."""

_UG = 1e-6 * G  # one micro-g [m/s²]
_ANY = Interval()


@dataclass(frozen=True)
class SensorParams(Validated):
    """The sensor set of a quarter vessel: noise, bias and latency (defaults: the stated classes above)."""

    acc_noise: float = param(
        80.0 * _UG, "m/s1.5", "accelerometer noise density, m/s² per √Hz (ADXL357 class)", NONNEGATIVE
    )
    acc_bias: float = param(0.0, "m/s2", "accelerometer bias left after calibration (constant)", _ANY)
    acc_bias_walk: float = param(
        7.5e-3 * G / 60.0,
        "m/s2.5",
        "random walk the estimator allows the bias, m/s² per √s (0: no bias state)",
        NONNEGATIVE,
    )
    travel_noise: float = param(1e-4, "m", "strut travel sensor noise, RMS per sample", NONNEGATIVE)
    pressure_noise: float = param(20.0, "Pa", "pontoon pressure sensor noise, RMS per sample", NONNEGATIVE)
    dp_dx: float = param(PAPER_DP_DX, "Pa/m", "slope of the pontoon pressure vs compression at the equilibrium")
    latency: float = param(
        0, "1", "0: U from the sample it is computed at; 1: one sample of computing delay", Interval(0, 1, True, True)
    )

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.latency not in (0.0, 1.0):
            raise InvalidValue("latency", self.latency, "0 or 1 (samples)")
        object.__setattr__(self, "latency", int(self.latency))

    @property
    def deflection_noise(self) -> float:
        """The pressure sensor's noise as pontoon deflection [m]: pressure_noise / dp_dx."""
        return self.pressure_noise / self.dp_dx

    def noise_std(self, period: float) -> np.ndarray:
        """RMS noise per sample of (acc, travel, deflection) at the sampling period T [s]."""
        _period(period)
        return np.array([self.acc_noise * math.sqrt(0.5 / period), self.travel_noise, self.deflection_noise])


class Measurement(NamedTuple):
    """What a controller measures at each sample: y = C x + bias + v, v ~ N(0, diag(std²)).

    x is eq (4)'s state [zs', zu', zs, zu, w]. A channel with walk > 0 gets a bias state in the
    estimator (a random walk of that intensity [unit/√s]); `bias` is the true constant bias.
    """

    names: tuple[str, ...]
    C: np.ndarray  #: (p, 5)
    std: np.ndarray  #: (p,) noise RMS per sample
    bias: np.ndarray  #: (p,) true constant bias
    walk: np.ndarray  #: (p,) bias random-walk intensity the estimator assumes (0: no bias state)
    latency: int  #: 0 or 1 sample of computing delay
    D: np.ndarray  #: (p,) reading per unit of the force that acted up to the sample (the strut's on zs''); (p, m)
    #: with m forces (a vessel's, one per end)


def measurement(vessel: VesselParams, sensors: SensorParams, period: float, force_at: str = "pontoon") -> Measurement:
    """The craft's sensors (`SENSORS`) on the vessel of eq (2), sampled every `period` seconds.

    With the force in the strut (`wavecat.plant.FORCE_AT`) the accelerometer reads the force that acted up to
    the sample, 1/ms per newton (`Measurement.D`): the force of the period before, which the controller knows.
    """
    ms, ks, bs = vessel.ms, vessel.ks, vessel.bs
    D = np.array([1.0 / ms if check_force_at(force_at) == "strut" else 0.0, 0.0, 0.0])
    C = np.array(
        [
            [-bs / ms, bs / ms, -ks / ms, ks / ms, 0.0],  # zs'' (eq 2's first line)
            [0.0, 0.0, 1.0, -1.0, 0.0],  # zs - zu
            [0.0, 0.0, 0.0, 1.0, -1.0],  # zu - w
        ]
    )
    return Measurement(
        SENSORS, C, sensors.noise_std(period),
        np.array([sensors.acc_bias, 0.0, 0.0]), np.array([sensors.acc_bias_walk, 0.0, 0.0]), sensors.latency, D,
    )  # fmt: skip


def vessel_measurement(model, sensors: SensorParams, period: float, force_at: str = "pontoon") -> Measurement:
    """The craft's sensors at every end of a half or whole vessel (`wavecat.vessels.VesselModel`), each sampled every
    `period` seconds: per end an accelerometer on the cabin above the strut (``acc_<end>``), the strut's travel
    sensor (``travel_<end>``) and the pontoon's pressure sensor as its deflection zu - w (``deflection_<end>``),
    each with the noise and bias of `sensors`; over the design model's state [x, w]
    (`wavecat.vessels.VesselModel.design_model`).

    With the forces in the struts (`force_at`) each accelerometer reads the forces that acted up to the sample
    (`Measurement.D`, one column per force), which the controller knows. For the quarter vessel (one end) this is
    `measurement` with the channels renamed.
    """
    out = model.outputs(force_at)
    ends = [e.name for e in model.ends]
    names = [f"{s}_{e}" for s in SENSORS for e in ends]
    rows = [out.names.index(n.replace("deflection_", "pontoon_")) for n in names]
    C = np.hstack([out.C[rows], out.Dw[rows]])
    D = out.Du[rows]
    ne = len(ends)
    std = np.repeat(sensors.noise_std(period), ne)
    bias = np.concatenate([np.full(ne, sensors.acc_bias), np.zeros(2 * ne)])
    walk = np.concatenate([np.full(ne, sensors.acc_bias_walk), np.zeros(2 * ne)])
    return Measurement(tuple(names), C, std, bias, walk, sensors.latency, D)


def full_state_measurement(std: float, latency: int = 0, n: int = 5) -> Measurement:
    """Every one of n states (eq 4's 5, or a vessel's design model's) measured with the same noise RMS: where LQG
    meets LQR as the noise goes to zero."""
    return Measurement(tuple(f"x{i}" for i in range(n)), np.eye(n), np.full(n, float(std)),
                       np.zeros(n), np.zeros(n), int(latency), np.zeros(n))  # fmt: skip


class SensorNoise:
    """The sensors' noise sample by sample: bias + std * N(0, 1) from a seeded PCG64 generator.

    `draw()` returns the noise of the next sample; `get_state` / `set_state` cover the generator (an
    FMU's saved state).
    """

    def __init__(self, std, bias, seed: int):
        self.std = np.asarray(std, dtype=float)
        self.bias = np.asarray(bias, dtype=float)
        self._rng = np.random.Generator(np.random.PCG64(int(seed)))

    def draw(self) -> np.ndarray:
        return self.bias + self.std * self._rng.standard_normal(self.std.size)

    def get_state(self) -> dict:
        return self._rng.bit_generator.state

    def set_state(self, state: dict) -> None:
        self._rng.bit_generator.state = state


def _period(period: float) -> None:
    if not (isinstance(period, (int, float)) and math.isfinite(period) and period > 0):
        raise InvalidValue("period", period, "(0, inf) s")
