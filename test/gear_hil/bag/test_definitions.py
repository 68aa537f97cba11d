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

"""Tests of gear_hil.bag.definitions: complete ros2msg definitions, as rosbag2 writes them."""

from pathlib import Path
import sys

from gear_hil.bag.definitions import message_definition
from gear_hil.base.errors import GearHilError, MessageDefinitionError
import pytest
from rosbags.typesys import get_types_from_msg

SHARE = Path(sys.prefix) / 'share'
SEP = '\n' + '=' * 80 + '\n'
TIME = 'MSG: builtin_interfaces/Time\n'


def _msg_file(type_name):
    pkg, _, name = type_name.split('/')
    return (SHARE / pkg / 'msg' / f'{name}.msg').read_text(encoding='utf-8')


def test_joint_state_definition_is_rosbag2s_concatenation():
    text = message_definition('sensor_msgs/msg/JointState')
    expected = (_msg_file('sensor_msgs/msg/JointState')
                + SEP + 'MSG: std_msgs/Header\n' + _msg_file('std_msgs/msg/Header')
                + SEP + TIME + _msg_file('builtin_interfaces/msg/Time'))
    assert text == expected
    assert message_definition('sensor_msgs/JointState') == text


def test_each_dependency_once_depth_first():
    text = message_definition('diagnostic_msgs/msg/DiagnosticArray')
    heads = [ln for ln in text.splitlines() if ln.startswith('MSG: ')]
    assert heads == ['MSG: diagnostic_msgs/DiagnosticStatus', 'MSG: diagnostic_msgs/KeyValue',
                     'MSG: std_msgs/Header', 'MSG: builtin_interfaces/Time']
    assert message_definition('rosgraph_msgs/msg/Clock').count('MSG: ') == 1


def test_arrays_bounds_constants_and_the_sys_prefix_fallback(tmp_path, monkeypatch):
    msg = tmp_path / 'share' / 'fake_msgs' / 'msg'
    msg.mkdir(parents=True)
    (msg / 'Thing.msg').write_text(
        '# a comment, Inner Ignored\nuint8 MODE_A=1  # constant\nfake_msgs/Inner[<=4] bounded\n'
        'Inner[] relative   # same type, package-relative\nwstring w\nstring<=8 s\n'
        'string<=5[3] names\nint32[3] fixed\nbuiltin_interfaces/Time stamp\n')
    (msg / 'Inner.msg').write_text('float64[<=3] v\n')
    monkeypatch.setenv('AMENT_PREFIX_PATH', str(tmp_path))
    message_definition.cache_clear()
    try:
        text = message_definition('fake_msgs/msg/Thing')
    finally:
        message_definition.cache_clear()
    # builtin_interfaces is not under tmp_path: found through sys.prefix
    assert text == ((msg / 'Thing.msg').read_text()
                    + SEP + TIME + _msg_file('builtin_interfaces/msg/Time')
                    + SEP + 'MSG: fake_msgs/Inner\n' + 'float64[<=3] v\n')
    types = get_types_from_msg(text, 'fake_msgs/msg/Thing')  # valid ros2msg for rosbags
    assert set(types) >= {'fake_msgs/msg/Thing', 'fake_msgs/msg/Inner',
                          'builtin_interfaces/msg/Time'}


def test_definitions_come_from_sys_prefix_without_ament_prefix_path(monkeypatch):
    monkeypatch.delenv('AMENT_PREFIX_PATH', raising=False)
    message_definition.cache_clear()
    try:
        assert message_definition('shape_msgs/msg/SolidPrimitive').startswith(
            _msg_file('shape_msgs/msg/SolidPrimitive'))
    finally:
        message_definition.cache_clear()


@pytest.mark.parametrize('name', ['nope_msgs/msg/Missing', 'JointState', 'a/b/c/d'])
def test_missing_or_malformed_type_is_a_one_line_error(name):
    with pytest.raises(MessageDefinitionError) as err:
        message_definition(name)
    assert name in str(err.value) and '\n' not in str(err.value)
    assert isinstance(err.value, (GearHilError, LookupError))


def test_missing_field_type_names_the_needing_type(tmp_path, monkeypatch):
    msg = tmp_path / 'share' / 'fake_msgs' / 'msg'
    msg.mkdir(parents=True)
    (msg / 'Outer.msg').write_text('gone_msgs/Gone g\n')
    monkeypatch.setenv('AMENT_PREFIX_PATH', str(tmp_path))
    message_definition.cache_clear()
    try:
        with pytest.raises(MessageDefinitionError, match='gone_msgs/msg/Gone.*fake_msgs/msg/Out'):
            message_definition('fake_msgs/msg/Outer')
    finally:
        message_definition.cache_clear()
