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

"""Tests of gear_hil.bag.qos: rosbag2's offered_qos_profiles YAML."""

from gear_hil.bag.qos import NO_QOS_PROFILES, qos_profiles_yaml
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
import yaml


def test_no_profiles_is_an_empty_list():
    assert qos_profiles_yaml([]) == NO_QOS_PROFILES == '[]'


def test_a_profile_is_rosbag2s_mapping():
    qos = QoSProfile(depth=7, reliability=ReliabilityPolicy.BEST_EFFORT,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
    (item,) = yaml.safe_load(qos_profiles_yaml([qos]))
    assert list(item) == ['history', 'depth', 'reliability', 'durability', 'deadline',
                          'lifespan', 'liveliness', 'liveliness_lease_duration',
                          'avoid_ros_namespace_conventions']
    assert (item['depth'], item['reliability'], item['durability']) == (
        7, 'best_effort', 'transient_local')
    assert set(item['deadline']) == {'sec', 'nsec'}
