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

"""Tests of gear_hil.base.params: declarative validation and YAML loading."""

import dataclasses
from dataclasses import dataclass
from pathlib import Path
import tempfile

from gear_control.params import ControllerParams
from gear_hil.base.errors import ParameterError, ParamsFileError
from gear_hil.base.params import (from_mapping, load_sections, load_yaml, param, Params,
                                  YAML_1_2_FLOAT)
from gear_hil.contract.node_params import (PidNodeParams, PlantNodeParams, RecorderParams,
                                           RunwayNodeParams)
from gear_hil.sim.simulate import SimConfig
from gear_sim.params import PlantParams
from hypothesis import example, given, reject, strategies as st
from param_strategies import leaf_value  # test/support/ (pytest.ini pythonpath)
import pytest
from runway_gen.params import RunwayParams
import yaml


@dataclass(frozen=True)
class _Inner(Params):
    mass_kg: float = param(1.0, 'a mass', unit='kg', min=0.0, min_exclusive=True)
    count: int = param(2, 'a count', min=0)
    name: str = param('a', 'a choice', choices=('a', 'b'))
    on: bool = param(True, 'a switch')


@dataclass(frozen=True)
class _Outer(Params):
    inner: _Inner = param(_Inner(), 'nested')
    length_m: float = param(2.0, 'a length', unit='m', max=10.0)


def test_ints_become_floats_and_nested_values_merge():
    p = from_mapping(_Outer, {'inner': {'mass_kg': 3}, 'length_m': 1})
    assert p.inner.mass_kg == 3.0 and isinstance(p.inner.mass_kg, float)
    assert p.inner.count == 2 and p.length_m == 1.0


@pytest.mark.parametrize('data, field, text', [
    ({'inner': {'mass_kg': 0.0}}, 'inner.mass_kg', 'must be > 0'),
    ({'inner': {'count': 1.5}}, 'inner.count', 'expected an integer'),
    ({'inner': {'count': True}}, 'inner.count', 'expected an integer'),
    ({'inner': {'mass_kg': True}}, 'inner.mass_kg', 'expected a number'),
    ({'inner': {'name': 'c'}}, 'inner.name', 'must be one of a, b'),
    ({'inner': {'on': 'yes'}}, 'inner.on', 'expected true or false'),
    ({'inner': 3}, 'inner', 'expected a mapping'),
    ({'length_m': 11.0}, 'length_m', 'must be <= 10'),
    ({'width_m': 1.0}, 'width_m', 'unknown parameter'),
])
def test_errors_name_the_field(data, field, text):
    with pytest.raises(ParameterError) as info:
        from_mapping(_Outer, data)
    assert info.value.field == field and text in str(info.value)


def test_direct_construction_is_validated():
    with pytest.raises(ParameterError, match='mass_kg'):
        _Inner(mass_kg=-1.0)


def test_describe_uses_the_fields_own_defaults():
    rows = {r['name']: r for r in _Outer.describe()}
    assert rows['inner.mass_kg']['default'] == 1.0 and rows['inner.mass_kg']['unit'] == 'kg'
    assert rows['length_m']['max'] == 10.0


def test_check_and_coerce_hooks_validate_and_normalise_a_field():
    def even(v):
        if len(v) % 2:
            raise ValueError(f'{v!r} has an odd length')

    @dataclasses.dataclass(frozen=True)
    class _Hooked(Params):
        code: str = param('ab', 'an even-length code; an integer is its text',
                          check=even, coerce=lambda v: str(v) if type(v) is int else v)

    assert _Hooked(code=12).code == '12'  # coerced before the type check
    assert from_mapping(_Hooked, {'code': 'abcd'}).code == 'abcd'
    with pytest.raises(ParameterError, match="^code: 'abc' has an odd length$"):
        from_mapping(_Hooked, {'code': 'abc'})
    with pytest.raises(ParameterError, match='^code: expected a string, got 1.5$'):
        _Hooked(code=1.5)
    row, = _Hooked.describe()  # the hooks stay out of the description; the ROS side
    assert 'check' not in row and 'coerce' not in row and row['dynamic_typing'] is True


def test_load_yaml_errors(tmp_path):
    with pytest.raises(ParamsFileError, match='cannot read'):
        load_yaml(tmp_path / 'missing.yaml')
    bad = tmp_path / 'bad.yaml'
    bad.write_text('a: [1,\n')
    with pytest.raises(ParamsFileError, match='cannot parse .* at line'):
        load_yaml(bad)
    empty = tmp_path / 'empty.yaml'
    empty.write_text('')
    assert load_yaml(empty) == {}


@pytest.mark.parametrize('text, words', [
    ('a: !!int x\n', "invalid literal for int() with base 10: 'x'"),
    ('a: 2001-02-30\n', 'day is out of range for month'),
])
def test_a_scalar_its_tag_refuses_is_a_one_line_params_file_error(tmp_path, text, words):
    f = tmp_path / 'p.yaml'
    f.write_text(text)
    with pytest.raises(ParamsFileError) as info:
        load_yaml(f)
    assert str(info.value) == f'cannot parse params file {f}: {words}'


def test_read_yaml_names_the_file_as_its_caller_says_and_raises_its_error(tmp_path):
    from gear_hil.base.params import read_yaml

    class Oops(Exception):
        pass

    f = tmp_path / 'x.yaml'
    f.write_text('- 1\n- 2\n')
    assert read_yaml(f, 'thing', Oops) == [1, 2]  # any YAML data: the caller checks it
    f.write_text('a: ' + '[' * 1500 + ']' * 1500 + '\n')
    with pytest.raises(Oops, match='^cannot parse thing: nested too deeply$'):
        read_yaml(f, 'thing', Oops)
    with pytest.raises(ParamsFileError, match=f'^cannot read params file {tmp_path}/no.yaml: '):
        read_yaml(tmp_path / 'no.yaml')


def test_yaml_exponents_without_a_dot_or_sign_are_floats(tmp_path):
    f = tmp_path / 'p.yaml'
    f.write_text('a: 5.8e9\nb: 1e-3\nc: 2\nd: .inf\ne: 1.0\nf: text\n')
    data = load_yaml(f)
    assert data == {'a': 5.8e9, 'b': 1e-3, 'c': 2, 'd': float('inf'), 'e': 1.0, 'f': 'text'}
    assert isinstance(data['c'], int)


def test_load_sections_reads_known_sections_and_names_an_unknown_one(tmp_path):
    from gear_hil.base.params import load_sections

    assert load_sections(None, ('a',)) == {}
    good = tmp_path / 'good.yaml'
    good.write_text('a: {x: 1.0}\nb: {}\n')
    assert load_sections(good, ('a', 'b')) == {'a': {'x': 1.0}, 'b': {}}
    with pytest.raises(ParameterError) as info:
        load_sections(good, ('a', 'c'))
    assert info.value.field == 'b'
    assert str(info.value).endswith(f'unknown section in {good} (expected a, c)')


def test_duplicate_keys_deep_nesting_and_multi_line_errors_are_refused(tmp_path):
    f = tmp_path / 'dup.yaml'
    f.write_text('airframe:\n  nose:\n    unsprung_mass_kg: 1.0\n    unsprung_mass_kg: 2.0\n')
    with pytest.raises(ParamsFileError, match="line 4: duplicate key 'unsprung_mass_kg'"):
        load_yaml(f)
    f.write_text('a: 1\nb: {x: 1, x: 2}\n')
    with pytest.raises(ParamsFileError, match="duplicate key 'x'"):
        load_yaml(f)
    f.write_text('a: 1\nb: {x: 1, y: 2}\nc: [{x: 1}, {x: 2}]\n')  # equal keys, other mappings
    assert load_yaml(f)['c'] == [{'x': 1}, {'x': 2}]
    f.write_text('a: ' + '[' * 1500 + ']' * 1500 + '\n')
    with pytest.raises(ParamsFileError, match='nested too deeply'):
        load_yaml(f)
    f.write_text('a: "\x00"\n')
    with pytest.raises(ParamsFileError) as info:
        load_yaml(f)
    assert '\n' not in str(info.value) and 'unacceptable character' in str(info.value)


def test_integers_must_fit_a_ros_int64_parameter():
    from runway_gen.params import RunwayParams

    assert from_mapping(RunwayParams, {'seed': 2 ** 63 - 1}).seed == 2 ** 63 - 1
    with pytest.raises(ParameterError, match='seed: must fit a 64-bit integer'):
        from_mapping(RunwayParams, {'seed': 2 ** 63})


def test_mixed_unknown_section_names_are_reported_not_sorted_into_a_type_error(tmp_path):
    f = tmp_path / 'p.yaml'
    f.write_text('1: 2\nfoo: 3\n')
    with pytest.raises(ParameterError, match='unknown section'):
        load_sections(f, ('airframe',))


@pytest.mark.parametrize('value, ok', [(0, True), (101, True), (232, True), (233, False),
                                       (-1, False), (True, False), (7.0, False)])
def test_check_domain_id(value, ok):
    from gear_hil.base.params import check_domain_id

    if ok:
        assert check_domain_id(value) == value
    else:
        with pytest.raises(ParameterError, match=r'ROS_DOMAIN_ID: must be an integer in 0\.\.232'):
            check_domain_id(value)


# --- Property-based (issue 5 item 6): arbitrary YAML-like input never raises anything but a
# ParameterError / ParamsFileError, and valid parameters round-trip. ------------------------

CLASSES = [SimConfig, PlantParams, ControllerParams, RunwayParams, PlantNodeParams,
           PidNodeParams, RunwayNodeParams, RecorderParams]
SECTIONS = ('airframe', 'actuator', 'controller', 'runway')

_SCALARS = st.one_of(st.none(), st.booleans(), st.integers(), st.floats(), st.text(max_size=6))
YAML_LIKE = st.recursive(_SCALARS, lambda inner: st.one_of(
    st.lists(inner, max_size=3),
    st.dictionaries(st.one_of(st.text(max_size=6), st.integers(), st.booleans()), inner,
                    max_size=3)), max_leaves=12)


def _set(tree: dict, dotted: str, value) -> None:
    *parents, leaf = dotted.split('.')
    for part in parents:
        if not isinstance(tree.get(part), dict):
            tree[part] = {}  # an earlier draw replaced this group by a leaf value
        tree = tree[part]
    tree[leaf] = value


def _only_parameter_errors(cls, data):
    """Build ``cls`` from ``data``: a result that round-trips, or a one-line ParameterError."""
    try:
        built = from_mapping(cls, data)
    except ParameterError as exc:
        assert '\n' not in str(exc)
        return None
    assert from_mapping(cls, built.to_dict()) == built
    return built


@given(st.sampled_from(CLASSES), YAML_LIKE)
@example(SimConfig, {'runway': {'seed': 2 ** 64}})
@example(SimConfig, {'duration_s': 1e308, 'dt_s': 1e-6})  # n_steps overflowed
@example(RunwayParams, {1: 2, 'seed': 1})
@example(SimConfig, {'\n': None})  # the unknown key is shown as '\n', on one line
def test_arbitrary_mappings_raise_only_parameter_errors(cls, data):
    _only_parameter_errors(cls, data)


@st.composite
def _mutated(draw):
    """Draw a class and its defaults, some leaves replaced by arbitrary values or keys added."""
    cls = draw(st.sampled_from(CLASSES))
    names = [row['name'] for row in cls.describe()]
    tree = cls().to_dict()
    for name in draw(st.lists(st.sampled_from(names), min_size=1, max_size=4, unique=True)):
        _set(tree, name, draw(YAML_LIKE))
    if draw(st.booleans()):
        _set(tree, draw(st.sampled_from(names)).rsplit('.', 1)[0] + '.' + draw(
            st.text('abcxyz_', min_size=1, max_size=5)), 1.0)
    return cls, tree


@given(_mutated())
def test_defaults_with_wrong_leaves_raise_only_parameter_errors(case):
    _only_parameter_errors(*case)


class _Dumper(yaml.SafeDumper):
    """A dumper that quotes strings load_yaml would read as YAML 1.2 floats ('0E0')."""


_Dumper.add_implicit_resolver('tag:yaml.org,2002:float', YAML_1_2_FLOAT, list('-+0123456789.'))


@st.composite
def _valid(draw):
    """Draw a class and a mapping of some of its leaves, each leaf valid on its own."""
    cls = draw(st.sampled_from(CLASSES))
    rows = cls.describe()
    tree = {}
    for row in draw(st.lists(st.sampled_from(rows), max_size=6, unique_by=lambda r: r['name'])):
        _set(tree, row['name'], draw(leaf_value(row)))
    return cls, tree


@given(_valid())
@example((RecorderParams, {'output_path': '0E0'}))  # a string that looks like a 1.2 float
def test_valid_parameters_round_trip_through_to_dict_and_yaml(case):
    cls, tree = case
    try:
        built = from_mapping(cls, tree)
    except ParameterError:
        reject()  # a cross-field rule (settle below duration, sigma for custom, ...)
    assert from_mapping(cls, built.to_dict()) == built
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / 'p.yaml'
        path.write_text(yaml.dump(built.to_dict(), Dumper=_Dumper), encoding='utf-8')
        assert from_mapping(cls, load_yaml(path)) == built  # 1e-05 is read back as a float


@given(st.one_of(YAML_LIKE.map(lambda v: yaml.safe_dump(v).encode()),
                 st.text(max_size=200).map(lambda t: t.encode('utf-8', 'surrogatepass')),
                 st.binary(max_size=200)))
@example(b'a: &x [*x]\n')
@example(b'airframe: !!python/name:os.system\n')
@example(b'? [1, 2]\n: 3\n')
@example(b'a: 1\na: 2\n')
@example(b'"\\n": 1\n')
def test_any_file_loads_or_raises_a_params_file_or_parameter_error(data):
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / 'p.yaml'
        path.write_bytes(data)
        try:
            sections = load_sections(path, SECTIONS)
        except (ParamsFileError, ParameterError) as exc:
            assert isinstance(exc, (OSError, ValueError)) and '\n' not in str(exc)
            return
    assert isinstance(sections, dict) and set(sections) <= set(SECTIONS)


def test_nested_turns_dotted_names_into_groups():
    from gear_hil.base.params import nested
    assert nested({'a': 1, 'b.c': 2, 'b.d.e': 3}) == {'a': 1, 'b': {'c': 2, 'd': {'e': 3}}}
    assert nested({}) == {}
