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

"""The offline simulator: runway, plant and controllers in one process.

The step order is the one the DDS stack uses, for every step k:

1. the runway gives ug_k and ug_dot_k under each gear;
2. the plant's sensors sample the strut deflection s(t_k);
3. in active mode each PID computes its valve command l_k from s(t_k)
   (passive mode: l_k = 0, the valve stays neutral);
4. the plant holds l_k, ug_k and ug_dot_k over [t_k, t_k + dt) and advances.

Statistics exclude the first ``settle_s`` seconds (the start from static equilibrium);
see docs/model.md for why the default is 5 s.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from gear_control import ControllerParams, DiscretePid
from gear_control.errors import LawError, MeasurementError
from gear_control.law import StrutSample
from gear_control.laws import LawSetup
from gear_control.pid import PidLaw
from gear_hil.base.errors import ParameterError
from gear_hil.base.gears import GEARS
from gear_hil.base.params import param, Params
from gear_hil.base.steps import step_time_ns
from gear_hil.contract.topics import imu_accel, imu_specific_force
from gear_hil.sim.stats import RunningMoments
from gear_sim import AirframePlant, OUTPUTS, PlantParams, ROW, Signals
from gear_sim.errors import UnstableError
import numpy as np
from runway_gen import RunwayGenerator, RunwayParams, RunwaySource

CHUNK_STEPS = 4096
CHUNK_VALUES = 2_000_000  # cap on floats per chunk buffer (16 MB), so batches stay in cache

#: The headline statistics: JSON key -> plant signal (strut travel is per gear).
RMS_KEYS = {
    'bounce_accel': 'bounce_accel_m_per_s2',
    'pitch_accel': 'pitch_accel_rad_per_s2',
    'roll_accel': 'roll_accel_rad_per_s2',
    'bounce_disp': 'bounce_m',
    'pitch_disp': 'pitch_rad',
    'roll_disp': 'roll_rad',
}
RMS_PER_GEAR = {'strut_travel': '{}_strut_m', 'active_force': '{}_active_force_n'}


@dataclass(frozen=True)
class SimConfig(Params):
    """One offline run: the model, the runway, the mode and the time grid."""

    plant: PlantParams = param(PlantParams(), 'airframe and actuator')
    controller: ControllerParams = param(ControllerParams(), 'one PID per gear')
    runway: RunwayParams = param(RunwayParams(), 'runway excitation')
    mode: str = param('active', 'passive (valves neutral) or active (PID)',
                      choices=('passive', 'active'))
    dt_s: float = param(0.001, 'fixed step', unit='s', min=1e-6, max=0.1)
    duration_s: float = param(30.0, 'simulated time', unit='s', min=0.0, min_exclusive=True,
                              max=1e7)  # n_steps stays an int64 (a ROS parameter)
    settle_s: float = param(5.0, 'initial time excluded from statistics', unit='s', min=0.0)

    def __post_init__(self) -> None:
        super().__post_init__()
        if not self.settle_s < self.duration_s:
            raise ParameterError('settle_s', f'must be below duration_s ({self.duration_s:g} s), '
                                 f'got {self.settle_s:g}')
        if self.settle_steps >= self.n_steps:
            raise ParameterError('settle_s', f'leaves no step to analyse at dt_s = '
                                 f'{self.dt_s:g} s ({self.n_steps} steps, '
                                 f'{self.settle_steps} settling)')

    @property
    def n_steps(self) -> int:
        """Number of steps, round(duration / dt)."""
        return int(round(self.duration_s / self.dt_s))

    @property
    def settle_steps(self) -> int:
        """Number of leading steps excluded from statistics."""
        return int(round(self.settle_s / self.dt_s))


@dataclass(frozen=True)
class SimResult:
    """Outcome of :func:`simulate`: statistics, and the full record when kept."""

    config: SimConfig
    moments: RunningMoments
    rows: np.ndarray | None
    valve_command_m: np.ndarray | None
    batch: int | None

    @property
    def time_s(self) -> np.ndarray:
        """Sample times t_k = k dt."""
        return np.arange(self.config.n_steps) * self.config.dt_s

    @property
    def signals(self) -> Signals:
        """All named plant signals over the whole run (needs ``keep=True``)."""
        if self.rows is None:
            raise ValueError('the run was not kept: call simulate(..., keep=True)')
        return AirframePlant(self.config.plant, self.config.dt_s).outputs(self.rows)

    def rms_of(self, name: str) -> np.ndarray:
        """RMS of one named signal after settling (per run for a batch)."""
        return self.moments.rms[..., OUTPUTS.index(name)]

    def rms(self, reduce=np.mean) -> dict:
        """Return the RMS table as a nested dict of floats.

        For a batch, ``reduce`` (default: the mean) combines the per-run values; pass
        ``reduce=None`` to keep one array per key.
        """
        def val(name: str):
            v = self.rms_of(name)
            return v if reduce is None else float(reduce(v))
        out = {key: val(sig) for key, sig in RMS_KEYS.items()}
        for key, pattern in RMS_PER_GEAR.items():
            out[key] = {g: val(pattern.format(g)) for g in GEARS}
        return out


def _controller(c: ControllerParams, dt: float, batch: int | None
                ) -> Callable[[np.ndarray], np.ndarray | tuple[float, ...]]:
    """Return the control law: strut deflections s_k (..., 3) -> valve commands l_k.

    A single run steps one scalar :class:`DiscretePid` per gear (the form a pid node
    runs; Python floats, the cheapest for three numbers); a batch steps one bank.
    Both give the same commands bit for bit.
    """
    gears = (c.nose, c.left_main, c.right_main)
    if batch is not None:
        return DiscretePid.bank(gears, dt, batch=batch).update
    nose, left, right = (DiscretePid(p, dt) for p in gears)

    def control(s: np.ndarray) -> tuple[float, float, float]:
        s_nose, s_left, s_right = s.tolist()
        return nose.update(s_nose), left.update(s_left), right.update(s_right)
    return control


def _pid_control(c: ControllerParams, plant: AirframePlant, dt: float, batch: int | None
                 ) -> Callable[[], np.ndarray | tuple[float, ...]]:
    """Return the PID's control step: the plant's strut deflection at t_k -> l_k."""
    pid = _controller(c, dt, batch)
    return lambda: pid(plant.strut_deflection())


def _law_control(law: LawSetup, plant: AirframePlant, dt: float, batch: int | None,
                 limit_m: float) -> Callable[[], np.ndarray]:
    """Return the control step of any law: the plant's strut sample at t_k -> l_k (..., 3).

    The sample is what the plant node publishes: s, its rate and the force held over the
    previous step, with the attachment-point acceleration when the law needs the IMU, as a
    controller reads it from the IMU topic (z - g of the published a + g, the same bits).
    The command is clipped to the valve's travel ``limit_m``, as the controller node clips
    it.
    """
    bank = law.spec.bank(law.params, dt, batch)
    imu = bool(getattr(bank, 'needs_imu', False))
    nan = np.full(plant.shape + (3,), np.nan)

    def control() -> np.ndarray:
        s, s_dot = plant.strut()
        accel = imu_accel(imu_specific_force(plant.attachment_accel())) if imu else nan
        sample = StrutSample(step_time_ns(plant.step_index, dt), s, s_dot,
                             plant.active_force(), accel)
        try:
            command = np.asarray(bank.update(sample), dtype=float)
        except LawError:
            raise
        except MeasurementError as exc:
            if not (np.all(np.isfinite(s)) and np.all(np.isfinite(s_dot))):
                raise  # the loop diverged (simulate says so)
            raise LawError(f'controller {law.name!r} refused the sample at '
                           f't = {plant.time_s:.3f} s: {exc}') from exc
        except Exception as exc:  # a user's law: name it, with the time
            raise LawError(f'controller {law.name!r} raised {type(exc).__name__} at '
                           f't = {plant.time_s:.3f} s: {exc}') from exc
        if command.shape != nan.shape:
            raise LawError(f'controller {law.name!r} returned shape {command.shape} at '
                           f't = {plant.time_s:.3f} s, not {nan.shape}')
        if not np.all(np.isfinite(command)):
            raise LawError(f'controller {law.name!r} returned a non-finite spool command '
                           f'at t = {plant.time_s:.3f} s')
        return np.clip(command, -limit_m, limit_m)
    return control


def simulate(config: SimConfig, batch: int | None = None, keep: bool = False,
             progress: Callable[[int, int], None] | None = None,
             runway: RunwaySource | None = None, law: LawSetup | None = None) -> SimResult:
    """Run the offline simulation; ``batch`` runs that many seeds vectorised together.

    Batch member i uses the runway generator's batch seeding (see runway_gen).
    ``progress(done_steps, total_steps)`` is called after every chunk. ``runway`` replaces
    the random runway of ``config.runway`` by another source (a measured profile or a
    bump, runway_gen.ProfileRunway) with the same dt; it needs ``batch=None``. ``law``
    replaces the PID of ``config.controller`` by another control law (active mode); the
    built-in ``pid`` runs the same code as the default, bit for bit.
    """
    dt, n = config.dt_s, config.n_steps
    af = config.plant.airframe
    if runway is None:
        runway = RunwayGenerator(config.runway, dt, af.wheelbase_m, batch=batch)
    elif batch is not None or runway.dt_s != dt:
        raise ValueError('a given runway source needs batch=None and the config dt_s')
    plant = AirframePlant(config.plant, dt, batch=batch)
    shape = plant.shape
    control = None
    if config.mode == 'active' and (law is None or law.spec.law_class is PidLaw):
        control = _pid_control(config.controller if law is None else law.params, plant, dt,
                               batch)
    elif config.mode == 'active':
        control = _law_control(law, plant, dt, batch, config.plant.actuator.spool_limit_m)
    moments = RunningMoments()
    rows = np.empty((n,) + shape + (ROW,)) if keep else None
    cmds = np.zeros((n,) + shape + (3,)) if keep else None
    chunk = max(16, min(CHUNK_STEPS, CHUNK_VALUES // (ROW * (batch or 1))))
    chunk_rows = np.empty((chunk,) + shape + (ROW,))
    chunk_cmds = np.zeros((chunk,) + shape + (3,))
    command = np.zeros(shape + (3,))
    settle = config.settle_steps
    for start in range(0, n, chunk):
        m = min(chunk, n - start)
        block = runway.generate(m)
        elev, rate = block.elevation_m, block.rate_m_per_s
        for j in range(m):
            if control is not None:
                command = chunk_cmds[j]
                try:
                    command[...] = control()
                except MeasurementError:
                    raise UnstableError(f'the closed loop diverged at t = {plant.time_s:.3f} s '
                                        '(non-finite strut deflection)') from None
            plant.step(command, elev[j], rate[j], record=chunk_rows[j])
        if keep:
            rows[start:start + m] = chunk_rows[:m]
            cmds[start:start + m] = chunk_cmds[:m]
        first = max(0, settle - start)
        if first < m:
            moments.add(plant.outputs(chunk_rows[first:m]).values)
        if progress is not None:
            progress(start + m, n)
    if not np.all(np.isfinite(moments.sumsq)):
        raise UnstableError('the simulation diverged (non-finite signals)')
    return SimResult(config, moments, rows, cmds, batch)
