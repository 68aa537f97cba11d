"""Tests of gear_hil.params: declarative validation and YAML loading."""

from dataclasses import dataclass

import pytest

from gear_hil.errors import ParameterError, ParamsFileError
from gear_hil.params import Params, from_mapping, load_sections, load_yaml, param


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


def test_yaml_exponents_without_a_dot_or_sign_are_floats(tmp_path):
    f = tmp_path / 'p.yaml'
    f.write_text('a: 5.8e9\nb: 1e-3\nc: 2\nd: .inf\ne: 1.0\nf: text\n')
    data = load_yaml(f)
    assert data == {'a': 5.8e9, 'b': 1e-3, 'c': 2, 'd': float('inf'), 'e': 1.0, 'f': 'text'}
    assert isinstance(data['c'], int)


def test_load_sections_reads_known_sections_and_names_an_unknown_one(tmp_path):
    from gear_hil.params import load_sections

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
    f.write_text('a: ' + '[' * 5000 + ']' * 5000 + '\n')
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
    from gear_hil.params import check_domain_id

    if ok:
        assert check_domain_id(value) == value
    else:
        with pytest.raises(ParameterError, match=r'ROS_DOMAIN_ID: must be an integer in 0\.\.232'):
            check_domain_id(value)
