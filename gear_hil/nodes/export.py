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

"""``gear-hil simulate --out``: an offline run written as the DDS stack records it.

Same topics, same stamps (t_k), the same CDR bytes (gear_hil.contract.messages.RAW, as the
nodes publish them) and the same writer as recorder_node, so analysis treats offline and
distributed runs alike. The controller state (contract v1.2) is what the controller nodes
would publish: :class:`ControllerReplay` answers the run's strut samples again with the
nodes' own objects (each gear's law in its SafeController, a centralised law in
CentralSafety), so its bytes equal a lockstep recording's.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from gear_control.central import CentralSafety
from gear_control.laws import LawSetup
from gear_control.pid import PidLaw
from gear_control.safety import SafeController, SafetyParams
from gear_control.state import ControllerState
from gear_hil import __version__
from gear_hil.bag.qos import qos_profiles_yaml
from gear_hil.bag.writer import new_recording
from gear_hil.base.gears import GEARS
from gear_hil.contract import messages as itf
from gear_hil.contract.topics import imu_accel, imu_specific_force
from gear_hil.sim.simulate import SimConfig, SimResult
from gear_sim import AirframePlant, OUTPUTS, ROW
from gear_sim.model import geometry_matrix, N_DOF, N_STATE
import numpy as np


class ControllerReplay:
    """The controllers of a run as the DDS stack starts them, answering samples again.

    As gear_hil.stack.run's node_parameters builds them: one law per gear (the PID of
    ``config.controller`` without ``law``) in a SafeController with the default safety
    parameters, or a centralised law's bank in a CentralSafety; passive in passive mode.
    ``answer(t_ns, values)`` takes the step's (s, s_dot, Q, a) per gear and returns each
    gear's (command, controller state values).
    """

    def __init__(self, config: SimConfig, law: LawSetup | None):
        dt, passive, safety = config.dt_s, config.mode == 'passive', SafetyParams()
        limit = config.plant.actuator.spool_limit_m
        self.central = None
        if law is not None and law.spec.centralised:
            self.central = CentralSafety(law.spec.bank(law.params, dt, None), safety, dt_s=dt,
                                         limit_m=limit, passive=passive)
            safes = self.central.gears
        elif law is None or law.spec.law_class is PidLaw:
            pid = config.controller if law is None else law.params
            safes = [SafeController(PidLaw(getattr(pid, g), dt), safety, dt_s=dt,
                                    limit_m=getattr(pid, g).output_limit_m, passive=passive)
                     for g in GEARS]
        else:
            safes = [SafeController(law.spec.construct(getattr(law.params, g), dt, g), safety,
                                    dt_s=dt, limit_m=limit, passive=passive) for g in GEARS]
        self.safes = safes
        self.states = [ControllerState(safe) for safe in safes]
        self._g_t = geometry_matrix(config.plant.airframe).T  # as AirframePlant's

    def answer(self, t_ns: int, rows, k: int, accel) -> list[tuple[float, tuple[float, ...]]]:
        """Return each gear's (command, state values) for step ``k`` of a run's ``rows``.

        The samples are those the plant node publishes, computed as it computes them
        (AirframePlant.strut: q G^T and q_dot G^T of the row, the force held from step
        k - 1, the attachment acceleration ``accel`` read back from the IMU's a + g), so the
        controllers' answers equal the stack's bit for bit; the recorded strut signals
        (the rows through the output matrix) may differ from those in the last bit.
        """
        row = rows[k]
        s = (row[:N_DOF] @ self._g_t).tolist()
        s_dot = (row[N_DOF:N_STATE] @ self._g_t).tolist()
        force = rows[k - 1, N_STATE + 6:].tolist() if k else [0.0] * 3
        a = [imu_accel(imu_specific_force(float(x))) for x in accel]
        values = list(zip(s, s_dot, force, a))
        if self.central is not None:
            decisions = self.central.sample(t_ns, values, t_ns)
        else:
            decisions = [safe.sample(t_ns, v[0], v[1], t_ns, v[2], v[3])
                         for safe, v in zip(self.safes, values)]
        return [(d.command_m, state.values(d)) for d, state in zip(decisions, self.states)]


def _imu_accels(config: SimConfig, result: SimResult) -> np.ndarray:
    """Return each step's attachment accelerations (n, 3), as the plant node's IMU samples."""
    plant = AirframePlant(config.plant, config.dt_s)
    sample_row = np.zeros(ROW)  # [x_k, w_(k-1)]: the plant's row when it samples t_k
    out = np.empty((config.n_steps, 3))
    for k in range(config.n_steps):
        sample_row[:N_STATE] = result.rows[k, :N_STATE]
        out[k] = plant.attachment_accel_of(sample_row)
        sample_row[N_STATE:] = result.rows[k, N_STATE:]
    return out


def _answers(config: SimConfig, result: SimResult, law: LawSetup | None, accel) -> tuple:
    """Return the controllers' state layouts and every step's answers; check the commands."""
    replay = ControllerReplay(config, law)
    nan3 = (math.nan,) * 3
    answers = []
    for k in range(config.n_steps):
        step = replay.answer(itf.step_time_ns(k, config.dt_s), result.rows, k,
                             nan3 if accel is None else accel[k])
        for i, (command, _) in enumerate(step):
            if command != result.valve_command_m[k, i]:
                raise ValueError(f'write_offline_mcap: the controllers of this law command '
                                 f'{command!r} m at step {k} ({GEARS[i]}), the run '
                                 f'{float(result.valve_command_m[k, i])!r} m: pass the law '
                                 'of the run')
        answers.append([values for _, values in step])
    layouts = [itf.controller_state_raw(g, st.names) for g, st in zip(GEARS, replay.states)]
    return layouts, answers


def write_offline_mcap(path: str | Path, config: SimConfig, result: SimResult,
                       run_config: dict | None = None, imu: bool = False,
                       law: LawSetup | None = None, state: bool = True) -> dict[str, int]:
    """Write a kept single run to ``path`` (never overwritten); return message counts.

    ``path``: an ``.mcap`` file, or a rosbag2 bag folder
    (:func:`gear_hil.bag.writer.new_recording`).

    ``imu``: write the airframe IMU topics too, as a plant with ``publish_imu`` does (the
    run's law needs them). ``state``: write the controller state topics, as the
    controllers of ``law`` (None: the PID of ``config.controller``) publish them; a law
    whose commands are not the run's is refused (ValueError) before anything is written.
    """
    if result.rows is None or result.batch is not None:
        raise ValueError('write_offline_mcap needs a single run simulated with keep=True')
    signals = result.signals.values
    accel = _imu_accels(config, result) if imu else None
    layouts, answers = _answers(config, result, law, accel) if state else ([], None)
    idx = {n: i for i, n in enumerate(OUTPUTS)}
    meta = {'config': json.dumps(run_config or config.to_dict()), 'version': __version__,
            'interface_version': str(itf.VERSION), 'timing': 'offline'}
    topics = itf.recorded_topics(imu, state)
    custom = {k: v for k, v in meta.items() if k != 'config'}
    with new_recording(path, metadata={'gear_hil': meta}, custom_data=custom) as w:
        for topic in topics:
            type_name = itf.TOPICS[topic]
            qos = qos_profiles_yaml([itf.topic_qos(topic, False)])
            w.add_channel(topic, type_name, metadata={'offered_qos_profiles': qos})

        raw = itf.RAW
        prev_force = np.zeros(3)
        for k in range(config.n_steps):
            t_ns = itf.step_time_ns(k, config.dt_s)
            row = signals[k]
            sig = {n: row[i] for n, i in idx.items()}
            w.write(itf.CLOCK, raw[itf.CLOCK].encode(t_ns), t_ns)
            w.write(itf.RUNWAY, raw[itf.RUNWAY].encode(
                t_ns, [sig[f'{g}_elevation_m'] for g in GEARS]
                + [sig[f'{g}_elevation_rate_m_per_s'] for g in GEARS]), t_ns)
            if accel is not None:
                for g, a in zip(GEARS, accel[k]):
                    w.write(itf.imu_topic(g), raw[itf.imu_topic(g)].encode(t_ns, (a,)), t_ns)
            for i, g in enumerate(GEARS):
                w.write(itf.strut_topic(g), raw[itf.strut_topic(g)].encode(t_ns, (
                    sig[f'{g}_strut_m'], sig[f'{g}_strut_rate_m_per_s'], prev_force[i])), t_ns)
                w.write(itf.valve_topic(g), raw[itf.valve_topic(g)].encode(
                    t_ns, (result.valve_command_m[k, i],)), t_ns)
                if answers is not None:
                    w.write(itf.controller_state_topic(g),
                            layouts[i].encode(t_ns, answers[k][i]), t_ns)
            state_raw, accel_raw = itf.airframe_raw(t_ns, sig)
            w.write(itf.AIRFRAME_STATE, state_raw, t_ns)
            w.write(itf.AIRFRAME_ACCEL, accel_raw, t_ns)
            prev_force = [sig[f'{g}_active_force_n'] for g in GEARS]
        counts = dict(w.counts)
        w.add_metadata('gear_hil.counts', {'expected_steps': str(config.n_steps),
                                           **{t: str(counts.get(t, 0)) for t in topics}})
    return counts
