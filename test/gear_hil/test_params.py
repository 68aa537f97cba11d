"""Tests of gear_hil.params: declarative validation and YAML loading."""

from dataclasses import dataclass

import pytest

from gear_hil.errors import ParameterError, ParamsFileError
from gear_hil.params import Params, from_mapping, load_yaml, param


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
