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

"""Tests of gear_hil.contract.ros_params: ROS parameters declared from parameter dataclasses."""

from dataclasses import dataclass
import math

from gear_control.params import NOSE_GAINS, PidParams
from gear_hil.base.errors import ParameterError
from gear_hil.base.params import describe_values, from_mapping, param, Params
from gear_hil.contract.node_params import (PidNodeParams, PlantNodeParams, RecorderParams,
                                           RunwayNodeParams)
from gear_hil.contract.ros_params import declare_params
from hypothesis import given, reject, strategies as st
from param_strategies import leaf_value  # test/support/ (pytest.ini pythonpath)
import pytest
from rcl_interfaces.msg import ParameterType
import rclpy
from rclpy.node import Node
from rclpy.parameter import Parameter
from runway_gen.params import RunwayParams

pytestmark = pytest.mark.ros  # every test builds rclpy nodes (DDS participants)

INT_LIMIT = 2 ** 63 - 1  # an open integer range ends at int64's limit


@dataclass(frozen=True)
class Inner(Params):
    """A nested group."""

    gain: float = param(0.5, 'a gain', unit='m/m', min=0.0, max=2.0)
    mode: str = param('a', 'a mode', choices=('a', 'b'))
    count: int = param(3, 'a count', min=1)


@dataclass(frozen=True)
class Outer(Params):
    """Every kind of leaf, one level of nesting."""

    inner: Inner = param(Inner(), 'nested group')
    rate_hz: float = param(10.0, 'a rate', unit='Hz', min=0.0, min_exclusive=True)
    offset_m: float = param(0.0, 'an unbounded offset', unit='m')
    upper: float = param(1.0, 'bounded above only', max=5.0)
    enabled: bool = param(True, 'on or off')
    label: str = param('x', 'a label')


NAMES = {'inner.gain', 'inner.mode', 'inner.count', 'rate_hz', 'offset_m', 'upper', 'enabled',
         'label'}


@pytest.fixture
def ctx():
    context = rclpy.Context()
    rclpy.init(context=context)
    nodes = []
    yield context, nodes
    for node in nodes:
        node.destroy_node()
    context.try_shutdown()


def make_node(ctx, **overrides):
    """Return a plain node with ``overrides`` as parameter overrides."""
    context, nodes = ctx
    node = Node('params_under_test', context=context,
                parameter_overrides=[Parameter(k, value=v) for k, v in overrides.items()])
    nodes.append(node)
    return node


def names(node):
    """Return the names of the parameters declared on ``node``."""
    return set(node.list_parameters([], 0).names)


def test_every_leaf_is_declared_with_its_dotted_name_and_default(ctx):
    node = make_node(ctx)
    before = names(node)               # rclpy's own, e.g. use_sim_time
    cfg = declare_params(node, Outer)
    assert cfg == Outer()
    assert names(node) - before == NAMES
    assert node.get_parameter('inner.gain').value == 0.5
    assert node.get_parameter('inner.mode').value == 'a'
    assert node.get_parameter('inner.count').value == 3
    assert node.get_parameter('enabled').value is True


def test_a_prefix_goes_in_front_of_every_name(ctx):
    node = make_node(ctx)
    before = names(node)
    declare_params(node, Outer, prefix='cfg.')
    assert names(node) - before == {f'cfg.{n}' for n in NAMES}


def test_descriptors_carry_description_unit_read_only_and_ranges(ctx):
    node = make_node(ctx)
    declare_params(node, Outer)
    d = {n: node.describe_parameter(n) for n in NAMES}
    assert d['inner.gain'].description == 'a gain [m/m]'
    assert d['rate_hz'].description == 'a rate [Hz]'
    assert d['label'].description == 'a label'
    assert d['inner.mode'].description == 'a mode (one of: a, b)'
    assert all(x.read_only for x in d.values())
    assert d['inner.gain'].type == ParameterType.PARAMETER_DOUBLE
    assert d['inner.count'].type == ParameterType.PARAMETER_INTEGER
    assert d['enabled'].type == ParameterType.PARAMETER_BOOL
    assert d['label'].type == ParameterType.PARAMETER_STRING

    def frange(name):
        (r,) = d[name].floating_point_range
        return r.from_value, r.to_value, r.step

    assert frange('inner.gain') == (0.0, 2.0, 0.0)
    assert frange('rate_hz') == (0.0, math.inf, 0.0)
    assert frange('upper') == (-math.inf, 5.0, 0.0)
    assert list(d['offset_m'].floating_point_range) == []
    (r,) = d['inner.count'].integer_range
    assert (r.from_value, r.to_value, r.step) == (1, INT_LIMIT, 1)
    assert list(d['inner.count'].floating_point_range) == []


def test_read_only_parameters_cannot_be_set_later(ctx):
    node = make_node(ctx)
    declare_params(node, Outer)
    (result,) = node.set_parameters([Parameter('inner.gain', value=1.0)])
    assert not result.successful
    assert node.get_parameter('inner.gain').value == 0.5


def test_read_only_false_allows_setting(ctx):
    node = make_node(ctx)
    declare_params(node, Outer, read_only=False)
    assert not node.describe_parameter('rate_hz').read_only
    (result,) = node.set_parameters([Parameter('rate_hz', value=20.0)])
    assert result.successful
    # rclpy still enforces the declared range.
    (result,) = node.set_parameters([Parameter('inner.gain', value=3.0)])
    assert not result.successful


def test_overrides_set_the_values(ctx):
    node = make_node(ctx, **{'inner.gain': 1.5, 'inner.mode': 'b', 'inner.count': 7,
                             'rate_hz': 0.25, 'offset_m': -1.0, 'enabled': False,
                             'label': 'run'})
    cfg = declare_params(node, Outer)
    assert cfg == Outer(inner=Inner(gain=1.5, mode='b', count=7), rate_hz=0.25, offset_m=-1.0,
                        enabled=False, label='run')


def test_prefixed_overrides_and_other_defaults(ctx):
    defaults = PidParams(gains=NOSE_GAINS)
    node = make_node(ctx, **{'pid.gains.ki_per_s': 2.0})
    cfg = declare_params(node, PidParams, prefix='pid.', defaults=defaults)
    assert cfg == defaults.replace(gains=NOSE_GAINS.replace(ki_per_s=2.0))
    assert node.get_parameter('pid.gains.kp').value == NOSE_GAINS.kp
    assert node.describe_parameter('pid.gains.kp').description.endswith('[m/m]')


@pytest.mark.parametrize('prefix', ['', 'cfg.'])
@pytest.mark.parametrize('name, value', [
    ('inner.gain', 'big'),            # wrong type (rclpy)
    ('inner.gain', 3.0),              # above the float range (rclpy)
    ('inner.count', 0),               # below the integer range (rclpy)
    ('inner.count', 1.0),             # a double for an integer (rclpy)
    ('rate_hz', 2),                   # an integer for a double (rclpy)
    ('enabled', 'yes'),               # wrong type (rclpy)
    ('inner.mode', 'c'),              # not a choice (dataclass)
    ('rate_hz', 0.0),                 # exclusive minimum (dataclass)
    ('offset_m', math.nan),           # not finite (dataclass)
])
def test_bad_values_raise_a_parameter_error_naming_the_parameter(ctx, prefix, name, value):
    node = make_node(ctx, **{prefix + name: value})
    with pytest.raises(ParameterError) as info:
        declare_params(node, Outer, prefix=prefix)
    assert info.value.field == prefix + name
    text = str(info.value)
    assert text.startswith(f'{prefix}{name}: ') and '\n' not in text


def test_cross_field_check_names_the_prefixed_field(ctx):
    node = make_node(ctx, **{'runway.sigma_m': 0.01})
    with pytest.raises(ParameterError) as info:
        declare_params(node, RunwayParams, prefix='runway.')
    assert info.value.field == 'runway.sigma_m' and 'custom' in str(info.value)


def test_an_override_never_declared_is_refused_by_name(ctx):
    from gear_hil.contract.ros_params import undeclared_overrides

    node = make_node(ctx, **{'inner.gian': 1.0, 'rate_hz': 2.0, 'zzz': 1})
    assert undeclared_overrides(node) == ['inner.gian', 'rate_hz', 'zzz']
    with pytest.raises(ParameterError) as info:
        declare_params(node, Outer)
    assert info.value.field == 'inner.gian' and 'unknown parameter' in str(info.value)
    assert undeclared_overrides(node) == ['inner.gian', 'zzz']  # rate_hz was declared


def test_complete_false_leaves_room_for_later_declarations(ctx):
    node = make_node(ctx, **{'extra': 1, 'rate_hz': 2.0})
    assert declare_params(node, Outer, complete=False).rate_hz == 2.0
    node.declare_parameter('extra', 0)
    from gear_hil.contract.ros_params import undeclared_overrides
    assert undeclared_overrides(node) == []


# --- Property-based (issue 5 item 6): any override values never raise anything but a
# ParameterError, and valid parameters round-trip through ROS parameters. -----------------

NODE_CLASSES = [PlantNodeParams, PidNodeParams, RunwayNodeParams, RecorderParams]
_INT64 = st.integers(-2 ** 63, 2 ** 63 - 1)
_ROS_SCALARS = [st.booleans(), _INT64, st.floats(), st.text(max_size=6)]
#: Every value a ROS parameter override can hold: a scalar or a non-empty homogeneous list.
ROS_VALUES = st.one_of(*_ROS_SCALARS, *(st.lists(s, min_size=1, max_size=3)
                                        for s in _ROS_SCALARS))


@pytest.fixture(scope='module')
def shared_context():
    context = rclpy.Context()
    rclpy.init(context=context)
    yield context
    context.try_shutdown()


def _declare(context, cls, overrides):
    node = Node('params_property', context=context,
                parameter_overrides=[Parameter(k, value=v) for k, v in overrides.items()])
    try:
        return declare_params(node, cls)
    finally:
        node.destroy_node()


@st.composite
def _overrides(draw):
    """Draw a node class and overrides: mostly its own leaf names, sometimes others."""
    cls = draw(st.sampled_from(NODE_CLASSES))
    leaves = [row['name'] for row in cls.describe()]
    names = st.one_of(st.sampled_from(leaves), st.from_regex(r'[a-z][a-z_.]{0,8}[a-z]',
                                                             fullmatch=True))
    return cls, draw(st.dictionaries(names, ROS_VALUES, max_size=4))


@given(case=_overrides())
def test_any_overrides_raise_only_parameter_errors(shared_context, case):
    cls, overrides = case
    try:
        built = _declare(shared_context, cls, overrides)
    except ParameterError as exc:
        assert '\n' not in str(exc) and exc.field
        return
    assert all(name in {r['name'] for r in cls.describe()} for name in overrides)
    assert _declare(shared_context, cls, {}) == cls() and isinstance(built, cls)


@st.composite
def _valid_overrides(draw):
    """Draw a node class and valid values for some of its leaves."""
    cls = draw(st.sampled_from(NODE_CLASSES))
    rows = draw(st.lists(st.sampled_from(cls.describe()), max_size=5,
                         unique_by=lambda r: r['name']))
    return cls, {row['name']: draw(leaf_value(row)) for row in rows}


@given(case=_valid_overrides())
def test_valid_values_round_trip_through_ros_parameters(shared_context, case):
    cls, flat = case
    tree = {}
    for name, value in flat.items():
        *parents, leaf = name.split('.')
        node = tree
        for part in parents:
            node = node.setdefault(part, {})
        node[leaf] = value
    try:
        expected = from_mapping(cls, tree)
    except ParameterError:
        reject()  # a cross-field rule
    assert _declare(shared_context, cls, flat) == expected
    leaves = {row['name']: row['default'] for row in describe_values(expected)}
    assert _declare(shared_context, cls, leaves) == expected  # every leaf given: same object
