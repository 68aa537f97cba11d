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

"""Tests of gear_hil.contract.node_params: one declaration for each node and for its launcher."""

from pathlib import Path

from gear_control.laws import LawSetup, load_law
from gear_hil.base.errors import ParameterError
from gear_hil.base.params import from_mapping
from gear_hil.contract.node_params import (ControllerNodeParams, PidNodeParams, PlantNodeParams,
                                           RecorderParams, RunwayNodeParams)
from gear_hil.sim.simulate import SimConfig
from gear_hil.stack.run import node_parameters
import pytest

CLASSES = {'plant_node': PlantNodeParams, 'runway_node': RunwayNodeParams,
           'recorder_node': RecorderParams, 'pid_nose': PidNodeParams,
           'pid_left_main': PidNodeParams, 'pid_right_main': PidNodeParams}


def test_a_law_other_than_the_pid_goes_to_every_controller_with_its_gears_parameters():
    spec = load_law('compensated-skyhook')
    law = LawSetup(spec, spec.params({'nose': {'damping_fraction': 0.5}}))
    files = node_parameters(SimConfig(), False, Path('x.mcap'), {}, law=law)
    for gear in ('nose', 'left_main', 'right_main'):
        values = dict(files[f'pid_{gear}']['ros__parameters'])
        assert values.pop('gear') == gear
        assert values.pop('controller') == 'compensated-skyhook'
        assert values.pop('law') == getattr(law.params, gear).to_dict()
        assert from_mapping(ControllerNodeParams, values) == ControllerNodeParams()
    assert files['pid_nose']['ros__parameters']['law']['damping_fraction'] == 0.5
    assert files['pid_left_main']['ros__parameters']['law']['damping_fraction'] == 0.8


def test_launcher_parameters_are_valid_node_parameters():
    cfg = from_mapping(SimConfig, {'mode': 'passive', 'dt_s': 0.002, 'duration_s': 4.0,
                                   'settle_s': 1.0, 'runway': {'seed': 9}})
    files = node_parameters(cfg, False, Path('x.mcap'), {'a': 1})
    assert set(files) == set(CLASSES)
    for name, cls in CLASSES.items():
        values = dict(files[name]['ros__parameters'])
        values.pop('gear', None)
        assert values.pop('controller', 'pid') == 'pid'
        p = from_mapping(cls, values)
        if hasattr(p, 'dt_s'):
            assert p.dt_s == 0.002
    assert files['recorder_node']['ros__parameters']['expected_steps'] == 2000
    assert files['runway_node']['ros__parameters']['runway']['seed'] == 9
    assert files['pid_left_main']['ros__parameters']['passive'] is True
    assert files['pid_nose']['ros__parameters']['gear'] == 'nose'
    assert files['pid_nose']['ros__parameters']['pid']['gains']['kp'] == 0.1
    rt = node_parameters(cfg, True, Path('x.mcap'), {})
    assert rt['recorder_node']['ros__parameters']['expected_steps'] == 0
    assert rt['plant_node']['ros__parameters']['realtime'] is True


@pytest.mark.parametrize('cls, data, field', [
    (PlantNodeParams, {'dt_s': 0.0}, 'dt_s'),
    (PlantNodeParams, {'recorders': -1}, 'recorders'),
    (RunwayNodeParams, {'lookahead_steps': 5000}, 'lookahead_steps'),
    (RecorderParams, {'flush_period_s': 0.0}, 'flush_period_s'),
    (PidNodeParams, {'pid': {'gains': {'kp': -1.0}}}, 'pid.gains.kp'),
    (PidNodeParams, {'safety': {'resume_after_samples': 0}}, 'safety.resume_after_samples'),
    (PidNodeParams, {'dt_s': 0.01, 'safety': {'strut_timeout_s': 0.005}},
     'safety.strut_timeout_s'),
])
def test_bad_values_name_the_parameter(cls, data, field):
    with pytest.raises(ParameterError) as info:
        from_mapping(cls, data)
    assert info.value.field == field


@pytest.mark.parametrize('data, field', [
    ({'on_controller_loss': 'ignore'}, 'on_controller_loss'),
    ({'controller_timeout_s': 0.0}, 'controller_timeout_s'),
    ({'command_timeout_s': -0.001}, 'command_timeout_s'),
    ({'start_time_s': -1.0}, 'start_time_s'),
    ({'start_time_s': 30.0}, 'start_time_s'),          # not before the end (duration 30 s)
    ({'start_time_s': 29.9996}, 'start_time_s'),       # rounds to the last step + 1
    ({'emulator': {'dropout_probability': 2.0}}, 'emulator.dropout_probability'),
])
def test_plant_safety_parameters_are_validated(data, field):
    with pytest.raises(ParameterError) as info:
        from_mapping(PlantNodeParams, data)
    assert info.value.field == field


def test_plant_safety_parameter_defaults():
    p = from_mapping(PlantNodeParams, {'start_time_s': 29.999, 'on_controller_loss': 'passive'})
    assert p.start_time_s == 29.999 and p.on_controller_loss == 'passive'
    d = PlantNodeParams()
    assert (d.command_timeout_s, d.controller_timeout_s, d.on_controller_loss,
            d.start_time_s, d.emulator.enabled) == (0.02, 2.0, 'fail', 0.0, False)


def test_the_pid_stale_timeout_defaults_to_five_periods_at_any_step():
    for dt in (0.001, 0.002, 0.01, 0.1):
        p = from_mapping(PidNodeParams, {'dt_s': dt})
        assert p.safety.strut_timeout_s == 0.0
        assert p.safety.timeout_s(p.dt_s) == pytest.approx(5 * dt)
    p = from_mapping(PidNodeParams, {'dt_s': 0.002, 'safety': {'strut_timeout_s': 0.0025}})
    assert p.safety.timeout_s(p.dt_s) == 0.0025


def test_a_law_gets_the_plants_spool_travel_and_no_empty_law_group():
    from gear_control.laws import LawSpec
    from stand_in_laws import NeutralLaw  # test/support/

    spec = LawSpec('mine:Bare', NeutralLaw)
    cfg = from_mapping(SimConfig, {'plant': {'actuator': {'spool_limit_m': 0.002}}})
    files = node_parameters(cfg, False, Path('x.mcap'), {}, law=LawSetup(spec, spec.params()))
    values = files['pid_nose']['ros__parameters']
    assert 'law' not in values  # rcl refuses an empty map in a params file
    assert values['controller'] == 'mine:Bare' and values['command_limit_m'] == 0.002


def test_the_live_view_is_a_node_of_the_run_only_when_asked():
    from gear_hil.contract.node_params import live_url, LiveParams

    plain = node_parameters(SimConfig(), False, Path('x.mcap'), {})
    assert 'live_node' not in plain
    assert plain['plant_node']['ros__parameters']['viewers'] == 0
    files = node_parameters(SimConfig(), True, Path('x.mcap'), {}, live=('0.0.0.0', 9000))
    # the plant waits for live_node's readers too: they must not stand in for a node's
    assert files['plant_node']['ros__parameters']['viewers'] == 1
    assert from_mapping(LiveParams, files['live_node']['ros__parameters']) == LiveParams(
        host='0.0.0.0', port=9000, realtime=True)
    assert live_url('0.0.0.0', 9000) == 'ws://127.0.0.1:9000'  # where a client on this host goes
    assert live_url('::1', 8765) == 'ws://[::1]:8765'
    with pytest.raises(ParameterError, match='port'):
        from_mapping(LiveParams, {'port': 70000})


@pytest.mark.parametrize('name, ok', [('', True), ('gear_bridge', True), ('/rig/bridge', True),
                                      ('my bridge', False), ('2bridge', False),
                                      ('rig//bridge', False)])
def test_the_kits_lifecycle_node_is_a_ros_node_name(name, ok):
    from gear_hil.contract.node_params import ConformanceNodeParams

    if ok:
        assert ConformanceNodeParams(lifecycle_node=name).lifecycle_node == name
    else:
        with pytest.raises(ParameterError, match='not a ROS node name'):
            ConformanceNodeParams(lifecycle_node=name)
