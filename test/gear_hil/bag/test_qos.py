"""Tests of gear_hil.bag.qos: rosbag2's offered_qos_profiles YAML."""

from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
import yaml

from gear_hil.bag.qos import NO_QOS_PROFILES, qos_profiles_yaml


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
