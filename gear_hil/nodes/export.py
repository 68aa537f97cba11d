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
distributed runs alike.
"""

from __future__ import annotations

import json
from pathlib import Path

from gear_hil import __version__
from gear_hil.bag.qos import qos_profiles_yaml
from gear_hil.bag.writer import new_recording
from gear_hil.base.gears import GEARS
from gear_hil.contract import messages as itf
from gear_hil.sim.simulate import SimConfig, SimResult
from gear_sim import AirframePlant, OUTPUTS, ROW
from gear_sim.model import N_STATE
import numpy as np


def write_offline_mcap(path: str | Path, config: SimConfig, result: SimResult,
                       run_config: dict | None = None, imu: bool = False) -> dict[str, int]:
    """Write a kept single run to ``path`` (never overwritten); return message counts.

    ``path``: an ``.mcap`` file, or a rosbag2 bag folder
    (:func:`gear_hil.bag.writer.new_recording`).

    ``imu``: write the airframe IMU topics too, as a plant with ``publish_imu`` does (the
    run's law needs them).
    """
    if result.rows is None or result.batch is not None:
        raise ValueError('write_offline_mcap needs a single run simulated with keep=True')
    signals = result.signals.values
    plant = AirframePlant(config.plant, config.dt_s) if imu else None
    sample_row = np.zeros(ROW)  # [x_k, w_(k-1)]: the plant's row when it samples t_k
    idx = {n: i for i, n in enumerate(OUTPUTS)}
    meta = {'config': json.dumps(run_config or config.to_dict()), 'version': __version__,
            'interface_version': str(itf.VERSION), 'timing': 'offline'}
    topics = itf.recorded_topics(imu)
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
            if plant is not None:
                sample_row[:N_STATE] = result.rows[k, :N_STATE]
                for g, a in zip(GEARS, plant.attachment_accel_of(sample_row)):
                    w.write(itf.imu_topic(g), raw[itf.imu_topic(g)].encode(t_ns, (a,)), t_ns)
                sample_row[N_STATE:] = result.rows[k, N_STATE:]
            for i, g in enumerate(GEARS):
                w.write(itf.strut_topic(g), raw[itf.strut_topic(g)].encode(t_ns, (
                    sig[f'{g}_strut_m'], sig[f'{g}_strut_rate_m_per_s'], prev_force[i])), t_ns)
                w.write(itf.valve_topic(g), raw[itf.valve_topic(g)].encode(
                    t_ns, (result.valve_command_m[k, i],)), t_ns)
            state, accel = itf.airframe_raw(t_ns, sig)
            w.write(itf.AIRFRAME_STATE, state, t_ns)
            w.write(itf.AIRFRAME_ACCEL, accel, t_ns)
            prev_force = [sig[f'{g}_active_force_n'] for g in GEARS]
        counts = dict(w.counts)
        w.add_metadata('gear_hil.counts', {'expected_steps': str(config.n_steps),
                                           **{t: str(counts.get(t, 0)) for t in topics}})
    return counts
