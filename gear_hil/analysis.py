"""Recorded runs as arrays, and the RMS table of a recording (pure: no rclpy).

The table uses the same keys as ``gear-hil simulate --json``, so offline and recorded
runs compare one to one. Statistics skip the first ``settle_s`` seconds of sim time.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gear_hil import topics as names
from gear_hil.recording import read_run


@dataclass(frozen=True)
class TopicArrays:
    """One topic's messages as columns: stamps (ns) and named fields (n, ...)."""

    stamp_ns: np.ndarray
    fields: dict[str, np.ndarray]

    def __getitem__(self, field: str) -> np.ndarray:
        return self.fields[field]


def _columns(type_name: str, msgs: list) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    if type_name == 'rosgraph_msgs/msg/Clock':
        t = np.array([m.clock.sec * 1_000_000_000 + m.clock.nanosec for m in msgs], np.int64)
        return t, {}
    t = np.array([m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec for m in msgs],
                 np.int64)
    if type_name == 'sensor_msgs/msg/JointState':
        return t, {f: np.array([list(getattr(m, f)) for m in msgs], float)
                   for f in ('position', 'velocity', 'effort')}
    if type_name == 'geometry_msgs/msg/AccelStamped':
        return t, {'bounce': np.array([m.accel.linear.z for m in msgs]),
                   'pitch': np.array([m.accel.angular.y for m in msgs]),
                   'roll': np.array([m.accel.angular.x for m in msgs])}
    return t, {}


def load_run(path: str | Path, topics=None) -> dict[str, TopicArrays]:
    """Decode the contract topics of a recording into arrays, ordered by stamp."""
    run = read_run(path)
    out = {}
    for topic in topics or names.STEP_TOPICS:
        if topic not in run.topics:
            continue
        rec = run[topic]
        t, cols = _columns(rec.type_name, rec.decode())
        order = np.argsort(t, kind='stable')
        out[topic] = TopicArrays(t[order], {k: v[order] for k, v in cols.items()})
    return out


def rms_table(path: str | Path, settle_s: float) -> dict:
    """RMS after ``settle_s`` of the fuselage responses and strut travel of a recording."""
    run = load_run(path, [names.AIRFRAME_STATE, names.AIRFRAME_ACCEL,
                          *[names.strut_topic(g) for g in names.GEARS]])

    def rms(topic: str, values: np.ndarray) -> float:
        keep = run[topic].stamp_ns >= int(round(settle_s * 1e9))
        return float(np.sqrt(np.mean(values[keep] ** 2)))

    acc, st = run[names.AIRFRAME_ACCEL], run[names.AIRFRAME_STATE]
    return {'bounce_accel': rms(names.AIRFRAME_ACCEL, acc['bounce']),
            'pitch_accel': rms(names.AIRFRAME_ACCEL, acc['pitch']),
            'roll_accel': rms(names.AIRFRAME_ACCEL, acc['roll']),
            'bounce_disp': rms(names.AIRFRAME_STATE, st['position'][:, 0]),
            'pitch_disp': rms(names.AIRFRAME_STATE, st['position'][:, 1]),
            'roll_disp': rms(names.AIRFRAME_STATE, st['position'][:, 2]),
            'strut_travel': {g: rms(names.strut_topic(g),
                                    run[names.strut_topic(g)]['position'][:, 0])
                             for g in names.GEARS}}
