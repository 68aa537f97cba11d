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

"""Tests of gear_hil.stack.faults: the scenario schema and the per-message fault logic."""

import math
import struct

from gear_hil.base.errors import GearHilError, ScenarioError
from gear_hil.stack.faults import (apply_corrupt, in_topic, NodeFault, NODES, publishers,
                                   remaps_for, restamp, run_nodes, Scenario, TopicFault,
                                   TopicInjector)
import numpy as np
import pytest

STRUT = '/gear/nose/strut'
MS = 1_000_000  # ns


def write(tmp_path, text, name='scenario.yaml'):
    """Write ``text`` to a scenario file and return its path."""
    path = tmp_path / name
    path.write_text(text, encoding='utf-8')
    return path


def injector(*faults, seed=0):
    """Return a TopicInjector over the given topic faults (indices 0, 1, ...)."""
    return TopicInjector(list(enumerate(faults)), seed)


def run(inj, stamps_ms):
    """Return the decisions of ``inj`` for messages stamped ``stamps_ms`` (payload: k)."""
    return [inj.decide(int(t * MS), payload=t) for t in stamps_ms]


# -- schema ---------------------------------------------------------------------------

FULL = """\
seed: 7
faults:
  - topic: /gear/nose/strut
    action: drop
    start_s: 2.0
    end_s: 3.0
    probability: 0.5
  - topic: /gear/left_main/valve_cmd
    action: delay
    start_s: 1
    delay_s: 0.05
  - {topic: /runway/excitation, action: duplicate, start_s: 0.5, end_s: 0.6}
  - {topic: /gear/nose/strut, action: corrupt, start_s: 4.0, field: effort, value: nan}
  - {topic: /gear/right_main/strut, action: corrupt, start_s: 4.0, field: position,
     value: -inf}
  - {topic: /airframe/state, action: corrupt, start_s: 4.0, field: velocity, value: 9.5}
  - {topic: /airframe/accel, action: freeze, start_s: 1.0, end_s: 2.0}
  - node: pid_nose
    action: kill
    at_s: 4.0
  - {node: pid_nose, action: restart, at_s: 5}
"""


def test_a_full_scenario_parses_into_frozen_faults(tmp_path):
    sc = Scenario.from_yaml(write(tmp_path, FULL))
    assert sc.seed == 7
    assert len(sc.topic_faults) == 7 and len(sc.node_faults) == 2
    drop = sc.topic_faults[0]
    assert drop == TopicFault(STRUT, 'drop', 2.0, 3.0, probability=0.5)
    assert sc.topic_faults[1].start_s == 1.0 and isinstance(sc.topic_faults[1].start_s, float)
    assert sc.topic_faults[1].end_s is None and sc.topic_faults[1].delay_s == 0.05
    assert math.isnan(sc.topic_faults[3].value) and sc.topic_faults[3].field == 'effort'
    assert sc.topic_faults[4].value == -math.inf
    assert sc.topic_faults[5].value == 9.5
    assert sc.node_faults == (NodeFault('pid_nose', 'kill', 4.0),
                              NodeFault('pid_nose', 'restart', 5.0))
    assert sc.faulted_topics() == ('/runway/excitation', STRUT, '/gear/right_main/strut',
                                   '/gear/left_main/valve_cmd', '/airframe/state',
                                   '/airframe/accel')
    with pytest.raises(AttributeError):
        drop.start_s = 0.0


def test_to_dict_round_trips_and_is_json_ready(tmp_path):
    import json

    sc = Scenario.from_yaml(write(tmp_path, FULL))
    data = json.loads(json.dumps(sc.to_dict()))
    assert data['faults'][3] == {'topic': STRUT, 'action': 'corrupt', 'start_s': 4.0,
                                 'probability': 1.0, 'field': 'effort', 'value': 'nan'}
    assert data['faults'][1] == {'topic': '/gear/left_main/valve_cmd', 'action': 'delay',
                                 'start_s': 1.0, 'delay_s': 0.05}
    assert Scenario.from_mapping(data).to_dict() == sc.to_dict()
    assert Scenario.from_mapping(data).topic_faults[:3] == sc.topic_faults[:3]


def test_an_empty_file_is_an_empty_scenario(tmp_path):
    sc = Scenario.from_yaml(write(tmp_path, ''))
    assert sc.topic_faults == () and sc.node_faults == () and sc.seed == 0
    assert sc.faulted_topics() == ()


BAD = [
    # (yaml, index, field, words in the message)
    ('faults: [{topic: /gear/tail/strut, action: drop, start_s: 1}]', 0, 'topic', 'unknown'),
    ('faults: [{topic: /diagnostics, action: drop, start_s: 1}]', 0, 'topic', 'unfaultable'),
    ('faults: [{topic: /gear/nose/controller_state, action: drop, start_s: 1}]', 0, 'topic',
     'unfaultable'),
    ('faults: [{topic: /clock, action: explode, start_s: 1}]', 0, 'action', 'explode'),
    ('faults: [{topic: /clock, action: drop, start_s: 1, colour: red}]', 0, 'colour',
     'unknown key'),
    ('faults: [{topic: /clock, action: drop, start_s: 2, end_s: 2}]', 0, 'end_s',
     'must be > start_s'),
    ('faults: [{topic: /clock, action: drop, start_s: 2, end_s: 1}]', 0, 'end_s',
     'must be > start_s'),
    ('faults: [{topic: /clock, action: drop, start_s: -1}]', 0, 'start_s', '>= 0'),
    ('faults: [{topic: /clock, action: drop, start_s: one}]', 0, 'start_s', 'number'),
    ('faults: [{topic: /clock, action: drop, start_s: .nan}]', 0, 'start_s', 'finite'),
    ('faults: [{topic: /clock, action: drop, start_s: true}]', 0, 'start_s', 'number'),
    ('faults: [{topic: /clock, action: drop}]', 0, 'start_s', 'missing'),
    ('faults: [{topic: /clock, start_s: 0}]', 0, 'action', 'missing'),
    ('faults: [{topic: /clock, action: drop, start_s: 0, probability: 1.5}]', 0,
     'probability', '[0, 1]'),
    ('faults: [{topic: /clock, action: drop, start_s: 0, probability: -0.1}]', 0,
     'probability', '[0, 1]'),
    ('faults: [{topic: /clock, action: delay, start_s: 0, delay_s: -0.1}]', 0, 'delay_s',
     '> 0'),
    ('faults: [{topic: /clock, action: delay, start_s: 0, delay_s: 0}]', 0, 'delay_s', '> 0'),
    ('faults: [{topic: /clock, action: delay, start_s: 0}]', 0, 'delay_s', 'missing'),
    ('faults: [{topic: /clock, action: freeze, start_s: 0, delay_s: 1}]', 0, 'delay_s',
     'does not apply to freeze'),
    ('faults: [{topic: /clock, action: delay, start_s: 0, delay_s: 1, probability: 1}]', 0,
     'probability', 'does not apply to delay'),
    ('faults: [{topic: /clock, action: corrupt, start_s: 0, field: position, value: nan}]',
     0, 'action', 'JointState and Imu topics only'),
    ('faults: [{topic: /airframe/accel, action: corrupt, start_s: 0, field: position, '
     'value: 1}]', 0, 'action', 'JointState'),
    ('faults: [{topic: /gear/nose/valve_cmd, action: corrupt, start_s: 0, field: effort, '
     'value: 1}]', 0, 'field', 'carries position'),
    ('faults: [{topic: /gear/nose/strut, action: corrupt, start_s: 0, field: mass, '
     'value: 1}]', 0, 'field', 'carries'),
    ('faults: [{topic: /gear/nose/strut, action: corrupt, start_s: 0, field: effort, '
     'value: lots}]', 0, 'value', 'nan, inf'),
    ('faults: [{topic: /gear/nose/strut, action: corrupt, start_s: 0, value: 1}]', 0,
     'field', 'missing'),
    ('faults: [{topic: /gear/nose/strut, action: corrupt, start_s: 0, field: effort}]', 0,
     'value', 'missing'),
    ('faults: [{node: pid_tail, action: kill, at_s: 1}]', 0, 'node', 'unknown node'),
    ('faults: [{node: pid_nose, action: drop, at_s: 1}]', 0, 'action', 'unknown node action'),
    ('faults: [{node: pid_nose, action: kill}]', 0, 'at_s', 'missing'),
    ('faults: [{node: pid_nose, action: kill, at_s: -2}]', 0, 'at_s', '>= 0'),
    ('faults: [{node: pid_nose, action: kill, at_s: 1, start_s: 1}]', 0, 'start_s',
     'unknown key'),
    ('faults: [{node: pid_nose, topic: /clock, action: kill, at_s: 1}]', 0, '',
     'exactly one of topic or node'),
    ('faults: [{action: kill, at_s: 1}]', 0, '', 'exactly one of topic or node'),
    ('faults: [[1, 2]]', 0, '', 'expected a mapping'),
    ('faults: [{topic: /clock, action: explode}]', 0, 'action', 'unknown topic action'),
    ('faults: [{topic: [/clock], action: drop, start_s: 0}]', 0, 'topic', 'a string'),
    ('faults: [{topic: /clock, action: {a: 1}, start_s: 0}]', 0, 'action', 'a string'),
    ('faults: [{node: 3, action: kill, at_s: 0}]', 0, 'node', 'a string'),
    ('faults: [{topic: /gear/nose/strut, action: corrupt, start_s: 0, field: [position], '
     'value: 1}]', 0, 'field', 'a string'),
    ('faults: [{topic: /clock, action: drop, start_s: 0, end_s: 1e400}]', 0, 'end_s',
     'finite'),
    ('faults: [{topic: /clock, action: drop, start_s: 1e300}]', 0, 'start_s', '<= 1e+07 s'),
    ('faults: [{topic: /clock, action: drop, start_s: 0, end_s: 1.1e7}]', 0, 'end_s',
     '<= 1e+07 s'),
    ('faults: [{topic: /clock, action: delay, start_s: 0, delay_s: 1e300}]', 0, 'delay_s',
     '<= 1e+07 s'),
    ('faults: [{node: pid_nose, action: kill, at_s: 1e300}]', 0, 'at_s', '<= 1e+07 s'),
    ('faults:\n  - {topic: /clock, action: drop, start_s: 0}\n  - {topic: /clock, '
     'action: drop, start_s: 0, end_s: 0}', 1, 'end_s', 'start_s'),
    ('faults: {topic: /clock}', None, 'faults', 'list of faults'),
    ('seed: -1', None, 'seed', 'integer'),
    ('seed: 1.5', None, 'seed', 'integer'),
    ('seeds: 1', None, 'seeds', 'unknown key'),
    ('- 1\n- 2', None, '', 'mapping'),
]


@pytest.mark.parametrize('text, index, field, words', BAD)
def test_every_invalid_scenario_is_one_line_naming_file_entry_and_field(
        tmp_path, text, index, field, words):
    path = write(tmp_path, text)
    with pytest.raises(ScenarioError) as info:
        Scenario.from_yaml(path)
    exc = info.value
    assert isinstance(exc, GearHilError) and isinstance(exc, ValueError)
    line = str(exc)
    assert '\n' not in line
    assert line.startswith(f'{path}: ')
    assert exc.index == index and exc.field == field
    if index is not None:
        assert f'faults[{index}]' in line
    if field:
        assert field in line
    assert words in line


@pytest.mark.parametrize('text, words', [
    ('faults: [{topic: /clock\n', 'cannot parse scenario at line'),
    ('a: b: c', 'cannot parse scenario'),
    ('\tfaults: []', 'cannot parse scenario'),
    ('faults: [{topic: /clock, action: drop, start_s: 0}]\nseed: 1\nseed: 2\n',
     "duplicate key 'seed'"),
    ('faults: ' + '[' * 1500 + ']' * 1500 + '\n', 'cannot parse scenario: nested too deeply'),
    ('seed: !!int x\n', 'cannot parse scenario: invalid literal'),
])
def test_malformed_yaml_is_a_scenario_error(tmp_path, text, words):
    path = write(tmp_path, text)
    with pytest.raises(ScenarioError) as info:
        Scenario.from_yaml(path)
    assert str(info.value).startswith(f'{path}: ') and words in str(info.value)
    assert '\n' not in str(info.value)


def test_unreadable_files_are_scenario_errors(tmp_path):
    with pytest.raises(ScenarioError, match='cannot read scenario'):
        Scenario.from_yaml(tmp_path / 'missing.yaml')
    path = tmp_path / 'binary.yaml'
    path.write_bytes(b'\xff\xfe\x00')
    with pytest.raises(ScenarioError, match='not UTF-8'):
        Scenario.from_yaml(path)


def test_times_up_to_the_longest_run_convert_to_int64_nanoseconds():
    import dataclasses

    from gear_hil.sim.simulate import SimConfig
    from gear_hil.stack.faults import MAX_TIME_S

    duration = next(f for f in dataclasses.fields(SimConfig) if f.name == 'duration_s')
    assert MAX_TIME_S == duration.metadata['max']  # the longest run gear-hil accepts
    f = TopicFault(STRUT, 'delay', MAX_TIME_S, delay_s=MAX_TIME_S)
    assert f.start_ns == 10 ** 16 < 2 ** 63
    assert injector(f).decide(f.start_ns).delay_s == MAX_TIME_S
    assert NodeFault('plant_node', 'kill', MAX_TIME_S).at_s == MAX_TIME_S
    with pytest.raises(ScenarioError, match='start_s: must be <= 1e'):
        TopicFault(STRUT, 'drop', 1e300)


def test_faults_built_in_python_are_validated_too():
    with pytest.raises(ScenarioError, match='end_s'):
        TopicFault(STRUT, 'drop', 1.0, 0.5)
    with pytest.raises(ScenarioError, match='at_s'):
        NodeFault('plant_node', 'kill', math.inf)
    with pytest.raises(ScenarioError, match='corrupt only'):
        TopicFault(STRUT, 'drop', 1.0, value=1.0)
    with pytest.raises(ScenarioError, match='delay only'):
        TopicFault(STRUT, 'freeze', 1.0, delay_s=1.0)
    with pytest.raises(ScenarioError, match='drop, duplicate and corrupt only'):
        TopicFault(STRUT, 'delay', 1.0, delay_s=1.0, probability=0.5)


# -- remaps ---------------------------------------------------------------------------

def test_remaps_send_each_faulted_publisher_to_the_relay_input(tmp_path):
    sc = Scenario.from_yaml(write(tmp_path, FULL))
    remaps = remaps_for(sc)
    assert set(remaps) == set(run_nodes()) == set(NODES) - {'central_controller'}
    assert remaps['plant_node'] == [
        '-r', f'{STRUT}:={in_topic(STRUT)}',
        '-r', '/gear/right_main/strut:=/fault_injection/in/gear/right_main/strut',
        '-r', '/airframe/state:=/fault_injection/in/airframe/state',
        '-r', '/airframe/accel:=/fault_injection/in/airframe/accel']
    assert remaps['runway_node'] == ['-r', '/runway/excitation:=/fault_injection/in'
                                     '/runway/excitation']
    assert remaps['pid_left_main'] == ['-r', '/gear/left_main/valve_cmd:=/fault_injection'
                                       '/in/gear/left_main/valve_cmd']
    assert remaps['pid_nose'] == [] and remaps['recorder_node'] == []
    clock = Scenario((TopicFault('/clock', 'drop', 1.0),))
    assert remaps_for(clock)['plant_node'] == ['-r', '/clock:=/fault_injection/in/clock']
    assert all(v == [] for v in remaps_for(Scenario()).values())


def test_a_centralised_run_has_one_controller_process_publishing_the_three_valves():
    assert run_nodes(True) == ('runway_node', 'plant_node', 'central_controller',
                               'recorder_node')
    assert run_nodes(False) == ('runway_node', 'plant_node', 'pid_nose', 'pid_left_main',
                                'pid_right_main', 'recorder_node')
    sc = Scenario((TopicFault('/gear/nose/valve_cmd', 'drop', 1.0),
                   TopicFault('/gear/right_main/valve_cmd', 'drop', 1.0),
                   TopicFault('/gear/left_main/imu', 'freeze', 1.0)))
    remaps = remaps_for(sc, central=True)
    assert set(remaps) == set(run_nodes(True))
    assert remaps['central_controller'] == [
        '-r', '/gear/nose/valve_cmd:=/fault_injection/in/gear/nose/valve_cmd',
        '-r', '/gear/right_main/valve_cmd:=/fault_injection/in/gear/right_main/valve_cmd']
    assert remaps['plant_node'] == ['-r', '/gear/left_main/imu:=/fault_injection/in/gear'
                                    '/left_main/imu']
    assert publishers()['/gear/nose/valve_cmd'] == 'pid_nose'
    assert publishers(True)['/gear/nose/valve_cmd'] == 'central_controller'
    assert NodeFault('central_controller', 'restart', 1.0).node == 'central_controller'


def test_the_imu_topics_take_every_fault_and_corrupt_their_acceleration():
    for action, extra in (('drop', {}), ('delay', {'delay_s': 0.01}), ('duplicate', {}),
                          ('freeze', {})):
        assert TopicFault('/gear/nose/imu', action, 1.0, **extra).topic == '/gear/nose/imu'
    f = TopicFault('/gear/nose/imu', 'corrupt', 1.0, field='linear_acceleration', value=1.0)
    assert f.value == 1.0
    with pytest.raises(ScenarioError, match="carries linear_acceleration; got 'position'"):
        TopicFault('/gear/nose/imu', 'corrupt', 1.0, field='position', value=1.0)
    with pytest.raises(ScenarioError, match='JointState and Imu topics only'):
        TopicFault('/airframe/accel', 'corrupt', 1.0, field='position', value=1.0)


# -- per-message logic ----------------------------------------------------------------

def test_drop_drops_exactly_the_window_and_reports_its_edges():
    inj = injector(TopicFault(STRUT, 'drop', 0.002, 0.004))
    out = run(inj, range(7))
    assert [d.drop for d in out] == [False, False, True, True, False, False, False]
    assert [d.passthrough for d in out] == [True, True, False, False, True, True, True]
    assert [e.message for e in out[2].events] == [f'drop {STRUT} started']
    assert [e.message for e in out[4].events] == [f'drop {STRUT} ended']
    assert sum(len(d.events) for d in out) == 2
    assert inj.counters[0].seen == 2 and inj.counters[0].hit == 2
    assert inj.counts() == {f'0.drop {STRUT}.seen': 2, f'0.drop {STRUT}.hit': 2}


def test_an_open_window_lasts_to_the_end():
    inj = injector(TopicFault(STRUT, 'drop', 0.003))
    assert [d.drop for d in run(inj, range(100))] == [False] * 3 + [True] * 97


def test_a_window_without_messages_still_starts_and_ends():
    inj = injector(TopicFault(STRUT, 'drop', 0.0021, 0.0022))
    out = run(inj, range(4))
    assert not any(d.drop for d in out)
    assert [e.what for e in out[3].events] == ['started', 'ended']


def test_delay_and_duplicate_compose_in_the_window():
    inj = injector(TopicFault(STRUT, 'delay', 0.001, 0.003, delay_s=0.05),
                   TopicFault(STRUT, 'delay', 0.002, 0.003, delay_s=0.01),
                   TopicFault(STRUT, 'duplicate', 0.002, 0.004))
    out = run(inj, range(5))
    assert [d.delay_s for d in out] == pytest.approx([0.0, 0.05, 0.06, 0.0, 0.0])
    assert [d.copies for d in out] == [1, 1, 2, 2, 1]
    assert out[2].hit == (0, 1, 2) and not any(d.drop for d in out)


def test_drop_wins_over_the_other_faults():
    inj = injector(TopicFault(STRUT, 'duplicate', 0.0), TopicFault(STRUT, 'drop', 0.001))
    out = run(inj, range(3))
    assert [d.drop for d in out] == [False, True, True] and out[0].copies == 2


def test_corrupt_names_field_and_value_and_apply_corrupt_writes_them():
    inj = injector(TopicFault(STRUT, 'corrupt', 0.001, 0.002, field='effort',
                              value=math.nan))
    out = run(inj, range(3))
    assert out[0].corrupt == () and out[2].corrupt == ()
    ((name, value),) = out[1].corrupt
    assert name == 'effort' and math.isnan(value)
    arrays = {'position': np.array([0.1]), 'velocity': np.array([0.2]),
              'effort': np.array([3.0, 4.0])}
    hit = apply_corrupt(arrays, out[1].corrupt + (('position', 1e6),))
    assert np.isnan(hit['effort']).all() and hit['position'][0] == 1e6
    assert hit['velocity'][0] == 0.2
    assert arrays['effort'][0] == 3.0  # the input is not modified
    with pytest.raises(ValueError, match='no field'):
        apply_corrupt({'position': np.zeros(1)}, (('effort', 1.0),))


def test_freeze_holds_the_last_message_before_the_window():
    inj = injector(TopicFault(STRUT, 'freeze', 0.003, 0.006))
    out = run(inj, range(8))
    assert [d.hold for d in out] == [None, None, None, 2, 2, 2, None, None]
    assert [d.stamp_ns for d in out] == [k * MS for k in range(8)]  # fresh stamps
    assert inj.counters[0].hit == 3


def test_freeze_from_the_first_message_holds_that_message():
    inj = injector(TopicFault(STRUT, 'freeze', 0.0))
    assert [d.hold for d in run(inj, range(4))] == [0, 0, 0, 0]


def test_freeze_then_corrupt_applies_both():
    inj = injector(TopicFault(STRUT, 'freeze', 0.002),
                   TopicFault(STRUT, 'corrupt', 0.003, field='position', value=5.0))
    out = run(inj, range(5))
    assert [d.hold for d in out] == [None, None, 1, 1, 1]
    assert out[3].corrupt == (('position', 5.0),) and out[2].corrupt == ()


@pytest.mark.parametrize('action', ['drop', 'duplicate', 'corrupt'])
def test_probabilities_are_seeded_and_roughly_the_share(action):
    extra = {'field': 'position', 'value': 1.0} if action == 'corrupt' else {}
    fault = TopicFault(STRUT, action, 0.0, probability=0.3, **extra)

    def hits(seed):
        return [bool(d.hit) for d in run(injector(fault, seed=seed), range(2000))]

    first = hits(3)
    assert hits(3) == first
    assert hits(4) != first
    assert 0.25 < np.mean(first) < 0.35
    always = TopicFault(STRUT, action, 0.0, **extra)  # probability 1 (the default)
    assert all(bool(d.hit) for d in run(injector(always), range(50)))


def test_each_fault_draws_from_its_own_stream():
    fault = TopicFault(STRUT, 'drop', 0.0, probability=0.5)
    alone = [d.drop for d in run(TopicInjector([(1, fault)], 9), range(300))]
    other = TopicFault(STRUT, 'duplicate', 0.0, probability=0.5)
    with_other = TopicInjector([(0, other), (1, fault)], 9)
    assert [d.drop for d in run(with_other, range(300))] == alone


def test_probability_zero_never_hits_but_counts_the_window():
    inj = injector(TopicFault(STRUT, 'drop', 0.0, probability=0.0))
    assert not any(d.drop for d in run(inj, range(50)))
    assert inj.counters[0].seen == 50 and inj.counters[0].hit == 0


def test_an_injector_serves_one_topic():
    with pytest.raises(ValueError, match='one TopicInjector per topic'):
        injector(TopicFault(STRUT, 'drop', 0.0), TopicFault('/clock', 'drop', 0.0))


def test_restamp_rewrites_only_the_leading_stamp():
    body = struct.pack('<iI', 3, 5) + b'\x07payload'
    data = b'\x00\x01\x00\x00' + body
    out = restamp(data, 12_000_000_345)
    assert out[:4] == data[:4] and out[12:] == data[12:]
    assert struct.unpack_from('<iI', out, 4) == (12, 345)
    big = b'\x00\x00\x00\x00' + struct.pack('>iI', 1, 2) + b'x'
    assert struct.unpack_from('>iI', restamp(big, 2_000_000_001), 4) == (2, 1)
    with pytest.raises(ValueError):
        restamp(b'\x00\x01\x00\x00', 0)


JUNK = [None, True, 0, -1, 1, 2.5, -0.0, 1e400, float('nan'), '', 'nan', 'x', '/clock',
        'drop', 'pid_nose', 'position', [], [1], {}, {'a': 1}, '\udcff']


def test_fuzzed_scenarios_either_parse_or_raise_one_line_scenario_errors():
    """Random mutations of valid entries: never another exception, never a bad object."""
    import random

    import yaml

    rng = random.Random(5)
    valid = yaml.safe_load(FULL)['faults']
    keys = sorted({k for e in valid for k in e} | {'probability', 'delay_s', 'colour'})
    parsed = 0
    for _ in range(2000):
        entries = []
        for _ in range(rng.randint(0, 3)):
            entry = dict(rng.choice(valid))
            for _ in range(rng.randint(0, 3)):
                op = rng.random()
                if op < 0.5:
                    entry[rng.choice(keys)] = rng.choice(JUNK + [rng.uniform(-5, 5)])
                elif op < 0.8 and entry:
                    entry.pop(rng.choice(sorted(entry)))
                else:
                    entry = rng.choice(JUNK)
                    break
            entries.append(entry)
        data = {'faults': entries} if rng.random() < 0.9 else rng.choice(JUNK)
        if isinstance(data, dict) and rng.random() < 0.2:
            data['seed'] = rng.choice(JUNK)
        try:
            sc = Scenario.from_mapping(data, 'fuzz.yaml')
        except ScenarioError as exc:
            assert str(exc).startswith('fuzz.yaml: ') and '\n' not in str(exc)
            continue
        parsed += 1
        for f in sc.topic_faults:
            assert f.end_s is None or f.end_s > f.start_s >= 0.0
            assert 0.0 <= f.probability <= 1.0 and math.isfinite(f.start_s)
        assert Scenario.from_mapping(sc.to_dict()).to_dict() == sc.to_dict()
    assert parsed > 100  # the fuzz also reaches valid scenarios
