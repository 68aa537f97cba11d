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

"""rosbag2's ``offered_qos_profiles`` channel metadata (pure: no rclpy, objects duck-typed)."""

from __future__ import annotations

from typing import Any, Iterable

import yaml

__all__ = ['NO_QOS_PROFILES', 'qos_profiles_yaml']

#: rosbag2's serialisation of "no offered QoS known": an empty YAML list.
NO_QOS_PROFILES = '[]'


def qos_profiles_yaml(profiles: Iterable[Any]) -> str:
    """Serialise QoS profiles as rosbag2's ``offered_qos_profiles`` channel metadata.

    Parameters
    ----------
    profiles : iterable
        Objects with the attributes of ``rclpy.qos.QoSProfile`` (e.g. the ``qos_profile`` of
        each ``node.get_publishers_info_by_topic(topic)`` entry): enum policies (``.name``),
        ``depth`` and durations (``.nanoseconds``).

    Returns
    -------
    str
        A YAML list, ``[]`` for no profiles.

    """
    def policy(value: Any) -> str:
        return str(getattr(value, 'name', value)).lower()

    def duration(value: Any) -> dict[str, int]:
        ns = int(getattr(value, 'nanoseconds', value))
        return {'sec': ns // 1_000_000_000, 'nsec': ns % 1_000_000_000}

    items = [{'history': policy(p.history), 'depth': int(p.depth),
              'reliability': policy(p.reliability), 'durability': policy(p.durability),
              'deadline': duration(p.deadline), 'lifespan': duration(p.lifespan),
              'liveliness': policy(p.liveliness),
              'liveliness_lease_duration': duration(p.liveliness_lease_duration),
              'avoid_ros_namespace_conventions': bool(p.avoid_ros_namespace_conventions)}
             for p in profiles]
    if not items:
        return NO_QOS_PROFILES
    return yaml.safe_dump(items, sort_keys=False, default_flow_style=False).rstrip('\n')
