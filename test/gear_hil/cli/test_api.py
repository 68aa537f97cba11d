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

"""Tests of gear_hil.cli.api: the run configuration from plain values, flags, outputs."""

from gear_hil.base.errors import CommandLineError, ParameterError
from gear_hil.base.params import from_mapping
from gear_hil.cli.api import (config_from_args, flag_message, FLAGS, new_output, runway_source,
                              sim_config)
from gear_hil.cli.main import build_parser
from gear_hil.sim.simulate import SimConfig
import pytest


def test_config_from_args_is_sim_config_of_the_option_values():
    args = build_parser().parse_args(['simulate', '--grade', 'C', '--speed', '5', '--seed', '3',
                                      '--dt', '0.002', '--duration', '4', '--settle', '1',
                                      '--tracks', 'delayed', '--coherence', '0.5'])
    assert config_from_args(args, 'passive') == sim_config(
        None, 'passive', 0.002, 4.0, 1.0, grade='C', speed=5.0, seed=3, tracks='delayed',
        coherence=0.5)


def test_sim_config_without_runway_values_is_the_default_runway(tmp_path):
    # What gear-hil paper builds: grade D, 18 m/s, seed 0; None leaves the file's value.
    base = sim_config(None, 'active', 0.001, 30.0, 5.0, grade='D', speed=18.0, seed=0)
    assert base == from_mapping(SimConfig, {'mode': 'active'})
    f = tmp_path / 'p.yaml'
    f.write_text('runway:\n  seed: 7\n  grade: B\n')
    cfg = sim_config(str(f), 'passive', 0.001, 10.0, 1.0, seed=2)
    assert (cfg.runway.seed, cfg.runway.grade, cfg.mode) == (2, 'B', 'passive')


def test_flag_message_names_the_flag_of_a_field():
    exc = ParameterError('runway.speed_m_per_s', 'must be > 0, got -1.0')
    assert exc.reason == 'must be > 0, got -1.0'
    assert str(exc) == 'runway.speed_m_per_s: must be > 0, got -1.0'
    assert flag_message(exc) == '--speed: must be > 0, got -1.0'
    other = ParameterError('airframe.fuselage_mass_kg', 'must be > 0, got -5.0')
    assert flag_message(other) == str(other)
    assert FLAGS['settle_s'] == '--settle'


def test_the_reason_of_a_parameter_error_is_the_message_without_the_field():
    nested = ParameterError('a.b', 'x: y')
    assert nested.reason == 'x: y' and str(nested) == 'a.b: x: y'
    bare = ParameterError('', 'no field')
    assert bare.reason == 'no field' and str(bare) == 'no field'


def test_new_output_never_names_an_existing_file(tmp_path):
    taken = tmp_path / 'taken.mcap'
    taken.write_bytes(b'')
    with pytest.raises(CommandLineError, match='--out: .*taken.mcap exists'):
        new_output(str(taken), 'run')
    with pytest.raises(CommandLineError, match='--out: directory .* does not exist'):
        new_output(str(tmp_path / 'no' / 'r.mcap'), 'run')
    assert new_output(str(tmp_path / 'r.mcap'), 'run') == tmp_path / 'r.mcap'


def test_runway_source_of_a_bump_and_of_a_bad_bump():
    cfg = from_mapping(SimConfig, {'duration_s': 2.0, 'settle_s': 0.0})
    parser = build_parser()
    args = parser.parse_args(['simulate', '--bump', '0.05,2,20'])
    runway, source = runway_source(args, cfg)
    assert runway is not None
    assert source == {'bump': {'height_m': 0.05, 'length_m': 2.0, 'start_m': 20.0}}
    assert runway_source(parser.parse_args(['simulate']), cfg) == (None, {'random': 'D'})
    with pytest.raises(CommandLineError, match='--bump: expected H,L,X0'):
        runway_source(parser.parse_args(['simulate', '--bump', '1,2']), cfg)


def test_require_ros_names_the_missing_module(monkeypatch):
    import importlib.util

    from gear_hil.cli.api import is_missing_ros, require_ros

    require_ros()  # installed here
    monkeypatch.setattr(importlib.util, 'find_spec',
                        lambda name: None if name == 'std_msgs' else object())
    with pytest.raises(ModuleNotFoundError) as exc:
        require_ros()
    assert exc.value.name == 'std_msgs' and is_missing_ros(exc.value)
    assert not is_missing_ros(ModuleNotFoundError('x', name='numpy'))
