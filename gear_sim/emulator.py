# Copyright 2026 gear_hil maintainers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""Hardware emulator (pure): what a real gear's sensors would report of the plant's strut.

plant_node in emulator mode publishes, instead of the exact strut deflection s and rate
s_dot at t_k, what a rig's sensors would measure: in this order, per gear and step,

1. measurement latency: the value of ``latency_steps`` steps earlier (before the first
   step, the first value; the stamp stays t_k, the time the sample is delivered);
2. sensor noise: zero-mean Gaussian, std ``strut_noise_std_m`` and
   ``strut_rate_noise_std_m_per_s``, from a generator seeded with ``seed``;
3. quantisation: rounded to the nearest multiple of ``strut_quantum_m`` and
   ``strut_rate_quantum_m_per_s`` (0: none);
4. dropouts: with ``dropout_probability`` a sample is lost. ``hold=False`` (real time)
   marks it as not to be published; ``hold=True`` (lockstep, where a missing sample would
   stall the controller's answer) publishes the last delivered measurement again.

The airframe IMU's attachment acceleration, when the plant publishes it, goes through the
same latency and dropouts as its gear's strut sample (it is sampled with it) and gets its
own noise (``imu_noise_std_m_per_s2``) and resolution (``imu_quantum_m_per_s2``), drawn
from a second generator so that the strut measurements of a seed stay the same.

Only what is measured changes: the physics step (gear_sim.plant.AirframePlant.step) is the
same as offline. Valve lag is the actuator's own ``valve_time_constant_s`` and
``transport_delay_s`` (gear_sim.actuator), which an emulator params file sets.
Every step draws the same random numbers whatever the settings, so a seed reproduces a run.
"""

from __future__ import annotations

from dataclasses import dataclass

from gear_hil.base.params import param, Params
import numpy as np


@dataclass(frozen=True)
class EmulatorParams(Params):
    """Sensor imperfections of the hardware-emulator mode of plant_node."""

    enabled: bool = param(False, 'publish emulated measurements instead of exact ones')
    seed: int = param(0, 'seed of the noise and dropout generator', min=0)
    strut_noise_std_m: float = param(0.0, 'std of the noise on s', unit='m', min=0.0)
    strut_rate_noise_std_m_per_s: float = param(0.0, 'std of the noise on s_dot', unit='m/s',
                                                min=0.0)
    strut_quantum_m: float = param(0.0, 'resolution of s (0: none)', unit='m', min=0.0)
    strut_rate_quantum_m_per_s: float = param(0.0, 'resolution of s_dot (0: none)',
                                              unit='m/s', min=0.0)
    latency_steps: int = param(0, 'measurement latency, whole steps', min=0, max=1000)
    dropout_probability: float = param(0.0, 'probability that a strut sample is lost',
                                       min=0.0, max=1.0)
    imu_noise_std_m_per_s2: float = param(0.0, 'std of the noise on the IMU acceleration',
                                          unit='m/s^2', min=0.0)
    imu_quantum_m_per_s2: float = param(0.0, 'resolution of the IMU acceleration (0: none)',
                                        unit='m/s^2', min=0.0)


@dataclass(frozen=True)
class Measurement:
    """One step's emulated strut samples, each (n_gears,)."""

    deflection_m: np.ndarray
    rate_m_per_s: np.ndarray
    delivered: np.ndarray  # bool: False for a dropout (not published, real time)
    dropped: np.ndarray    # bool: the sensor lost this sample (held or not delivered)
    accel_m_per_s2: np.ndarray | None = None  # the IMU's, when it was given one


def quantise(x, quantum: float) -> np.ndarray:
    """Round ``x`` to the nearest multiple of ``quantum`` (0: unchanged)."""
    x = np.asarray(x, float)
    return x.copy() if quantum == 0.0 else np.round(x / quantum) * quantum


class SensorEmulator:
    """Turns the exact strut samples of successive steps into emulated measurements.

    Call :meth:`measure` once per step, in step order.
    """

    def __init__(self, params: EmulatorParams, n_gears: int = 3, hold: bool = False):
        self.params, self.n_gears, self.hold = params, n_gears, hold
        self._rng = np.random.default_rng(params.seed)
        self._imu_rng = np.random.default_rng([params.seed, 1])  # its own stream
        self._history = np.zeros((params.latency_steps + 1, 3, n_gears))
        self._count = 0
        self._last = np.zeros((3, n_gears))
        self.dropouts = np.zeros(n_gears, dtype=int)

    def _delayed(self, value: np.ndarray) -> np.ndarray:
        n = len(self._history)
        if self._count == 0:
            self._history[...] = value  # before the first step: the first value
        self._history[self._count % n] = value
        self._count += 1
        return self._history[self._count % n].copy()

    def measure(self, deflection_m, rate_m_per_s, accel_m_per_s2=None) -> Measurement:
        """Return the measurement of this step from the exact s and s_dot, each (n_gears,).

        ``accel_m_per_s2`` (n_gears,), the exact attachment accelerations, adds the IMU's.
        """
        p = self.params
        imu = accel_m_per_s2 is not None
        shapes = {np.shape(v) for v in (deflection_m, rate_m_per_s, accel_m_per_s2)
                  if v is not None}
        if shapes != {(self.n_gears,)}:
            raise ValueError(f'expected {self.n_gears} deflections, rates and accelerations, '
                             f'got shape {np.shape(deflection_m)}, {np.shape(rate_m_per_s)} '
                             f'and {np.shape(accel_m_per_s2)}')
        exact = np.array([deflection_m, rate_m_per_s,
                          accel_m_per_s2 if imu else np.zeros(self.n_gears)], float)
        value = self._delayed(exact)
        noise = self._rng.standard_normal((2, self.n_gears))
        lost = self._rng.random(self.n_gears) < p.dropout_probability
        value[0] += p.strut_noise_std_m * noise[0]
        value[1] += p.strut_rate_noise_std_m_per_s * noise[1]
        value[0] = quantise(value[0], p.strut_quantum_m)
        value[1] = quantise(value[1], p.strut_rate_quantum_m_per_s)
        if imu:  # drawn only for the IMU: the strut stream is the same with or without it
            value[2] += p.imu_noise_std_m_per_s2 * self._imu_rng.standard_normal(self.n_gears)
            value[2] = quantise(value[2], p.imu_quantum_m_per_s2)
        self.dropouts += lost
        if self.hold:
            value[:, lost] = self._last[:, lost]
        self._last[:, ~lost] = value[:, ~lost]
        delivered = ~lost | self.hold
        return Measurement(value[0], value[1], delivered, lost, value[2] if imu else None)


def emulator_for(params: EmulatorParams, n_gears: int = 3, hold: bool = False
                 ) -> SensorEmulator | None:
    """Return the emulator of ``params``, or None unless ``params.enabled``."""
    return SensorEmulator(params, n_gears, hold) if params.enabled else None


def sensed(emulator: SensorEmulator | None, deflection_m, rate_m_per_s, accel_m_per_s2=None):
    """Return (s, s_dot, a, delivered) as sensed: exact, all delivered, without an emulator.

    ``a`` is the IMU's attachment acceleration, None when ``accel_m_per_s2`` is None.
    """
    if emulator is None:
        return deflection_m, rate_m_per_s, accel_m_per_s2, (True,) * len(deflection_m)
    m = emulator.measure(deflection_m, rate_m_per_s, accel_m_per_s2)
    return m.deflection_m, m.rate_m_per_s, m.accel_m_per_s2, m.delivered
