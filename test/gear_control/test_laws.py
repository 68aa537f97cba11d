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

"""Tests of gear_control.laws: finding laws by name, module:Class and entry point."""

from dataclasses import dataclass
import textwrap

from gear_control.errors import LawError
from gear_control.law import StrutSample
from gear_control.laws import available, BUILTIN, ENTRY_POINT_GROUP, LawSetup, load_law
from gear_control.params import ControllerParams
from gear_control.pid import PidLaw
from gear_control.skyhook import CompensatedSkyhook, Skyhook
from gear_hil.base.errors import ParameterError
from gear_hil.base.params import param, Params
import numpy as np
import pytest

DT = 0.001


@dataclass(frozen=True)
class HalfRateParams(Params):
    """A test law's parameters."""

    gain_m_per_m_per_s: float = param(0.01, 'spool per stroke rate', unit='s', min=0.0)


class HalfRate:
    """A test law without a bank: spool = gain x stroke rate."""

    Params = HalfRateParams
    needs_imu = False

    def __init__(self, params, dt_s):
        self.gain = params.gain_m_per_m_per_s

    def reset(self):
        """Nothing to clear."""

    def update(self, sample):
        """Return the command."""
        return self.gain * sample.stroke_rate_m_per_s

    def terms(self):
        """No terms."""
        return {}


@dataclass(frozen=True)
class SumParams(Params):
    """A centralised test law's parameters."""

    gain_n_s_per_m: float = param(1.0, 'force per summed stroke rate', unit='N s/m')
    imu: bool = param(False, 'whether it claims the IMU')


class SumOfRates:
    """A centralised test law: every gear's spool = gain x the sum of the three rates."""

    Params = SumParams
    centralised = True

    def __init__(self, params, dt_s, batch=None):
        self.gain, self.needs_imu = params.gain_n_s_per_m, params.imu
        self.batch = batch

    def reset(self):
        """Nothing to clear."""

    def update(self, sample):
        """Return the three commands."""
        rate = np.asarray(sample.stroke_rate_m_per_s)
        return np.broadcast_to(self.gain * rate.sum(axis=-1, keepdims=True), rate.shape)

    def terms(self):
        """No terms."""
        return {}


class NoUpdate:
    """Not a law."""

    def reset(self):
        """Nothing."""


class BadParams(HalfRate):
    """Params that are no Params dataclass."""

    Params = dict


def test_built_in_names_load_their_classes():
    assert list(BUILTIN) == ['pid', 'skyhook', 'compensated-skyhook', 'lqr']
    assert load_law('pid').law_class is PidLaw
    assert load_law('skyhook').law_class is Skyhook
    assert load_law('compensated-skyhook').law_class is CompensatedSkyhook
    assert load_law('pid').params_type is ControllerParams


def test_the_three_gear_parameters_take_each_gears_defaults():
    spec = load_law('compensated-skyhook')
    assert spec.params_type is load_law('compensated-skyhook').params_type  # one type
    p = spec.params({'left_main': {'damping_fraction': 0.5}})
    assert p.left_main.damping_fraction == 0.5
    assert p.right_main == CompensatedSkyhook.default_params('right_main')
    assert p.nose == CompensatedSkyhook.default_params('nose')
    with pytest.raises(ParameterError, match=r'nose\.damping_fraction'):
        spec.params({'nose': {'damping_fraction': 2.0}})
    with pytest.raises(ParameterError, match='tail'):
        spec.params({'tail': {}})


def test_a_centralised_law_has_one_flat_parameter_set_and_one_object():
    spec = load_law(f'{__name__}:SumOfRates')
    assert spec.centralised and not load_law('skyhook').centralised
    assert spec.params_type is SumParams and spec.sections == ('gain_n_s_per_m', 'imu')
    p = spec.params({'gain_n_s_per_m': 2.0})
    assert p == SumParams(gain_n_s_per_m=2.0)
    assert LawSetup(spec, p).to_dict() == {'law': f'{__name__}:SumOfRates',
                                           'params': {'gain_n_s_per_m': 2.0, 'imu': False}}
    for bad in ({'all_gears': {'gain_n_s_per_m': 2.0}}, {'left_main': {}}):
        with pytest.raises(ParameterError, match='is centralised: its parameters are one set'):
            spec.params(bad)
    with pytest.raises(ParameterError, match='gain'):
        spec.params({'gain': 1.0})
    bank = spec.bank(p, DT, 2)
    assert bank.batch == 2
    out = bank.update(StrutSample(0, np.zeros((2, 3)), np.ones((2, 3)), np.zeros((2, 3))))
    np.testing.assert_array_equal(out, np.full((2, 3), 6.0))
    assert not spec.needs_imu(p, DT) and spec.needs_imu(p.replace(imu=True), DT)
    for per_gear in (lambda: spec.build(p, DT), lambda: spec.construct(p, DT, 'nose'),
                     lambda: spec.per_gear(p)):
        with pytest.raises(LawError, match='is centralised: it runs as one law for three '
                           'gears'):
            per_gear()


def test_module_and_class_loads_a_users_law():
    spec = load_law(f'{__name__}:HalfRate')
    assert spec.law_class is HalfRate
    laws = spec.build(spec.params({'nose': {'gain_m_per_m_per_s': 0.5}}), DT)
    assert laws['nose'].update(StrutSample(0, 0.0, 2.0, 0.0)) == 1.0
    assert laws['left_main'].update(StrutSample(0, 0.0, 2.0, 0.0)) == pytest.approx(0.02)
    assert not spec.needs_imu(spec.params(), DT)


def test_a_law_without_a_bank_is_stepped_element_by_element():
    spec = load_law(f'{__name__}:HalfRate')
    bank = spec.bank(spec.params(), DT, batch=2)
    rate = np.arange(6.0).reshape(2, 3)
    out = bank.update(StrutSample(0, np.zeros((2, 3)), rate, np.zeros((2, 3))))
    np.testing.assert_allclose(out, 0.01 * rate)
    assert load_law('compensated-skyhook').bank(
        load_law('compensated-skyhook').params(), DT, 2).shape == (2, 3)


@pytest.mark.parametrize('name, needle', [
    ('nope', "unknown controller 'nope' (known: pid, skyhook, compensated-skyhook, lqr"),
    ('', 'non-empty'),
    ('no_such_module_xyz:Law', 'cannot import no_such_module_xyz'),
    (f'{__name__}:Missing', 'has no Missing'),
    (f'{__name__}:DT', 'is not a class'),
    (f'{__name__}:NoUpdate', 'has no update() method'),
    (f'{__name__}:BadParams', 'Params must be a frozen Params dataclass'),
    (':Law', 'expected module:Class'),
])
def test_a_bad_name_is_one_clear_error(name, needle):
    with pytest.raises(LawError) as info:
        load_law(name)
    assert needle in str(info.value) and '\n' not in str(info.value)
    assert isinstance(info.value, ValueError)


def test_a_module_that_fails_to_import_is_named(tmp_path, monkeypatch):
    (tmp_path / 'broken_law_mod.py').write_text('raise RuntimeError("no driver")\n')
    monkeypatch.syspath_prepend(str(tmp_path))
    with pytest.raises(LawError, match='importing broken_law_mod raised RuntimeError: no '
                       'driver'):
        load_law('broken_law_mod:Law')


def test_an_installed_entry_point_is_found_by_name(tmp_path, monkeypatch):
    # A distribution on the path (as pip installs one) registering a law in the group.
    (tmp_path / 'ep_law_pkg.py').write_text(textwrap.dedent("""
        from test_laws_support import HalfRate as Law
    """))
    (tmp_path / 'test_laws_support.py').write_text(textwrap.dedent(f"""
        from {__name__} import HalfRate
    """))
    info = tmp_path / 'ep_law_pkg-1.0.dist-info'
    info.mkdir()
    (info / 'METADATA').write_text('Metadata-Version: 2.1\nName: ep-law-pkg\nVersion: 1.0\n')
    (info / 'entry_points.txt').write_text(f'[{ENTRY_POINT_GROUP}]\nhalf-rate = ep_law_pkg:Law\n')
    monkeypatch.syspath_prepend(str(tmp_path))
    assert 'half-rate' in available()
    assert load_law('half-rate').law_class is HalfRate


def test_a_setup_holds_parameters_of_its_law():
    spec = load_law('skyhook')
    setup = LawSetup(spec, spec.params())
    assert setup.name == 'skyhook'
    assert setup.to_dict()['params']['nose']['damping_fraction'] == 0.0
    with pytest.raises(TypeError, match='params must be'):
        LawSetup(spec, ControllerParams())


def test_gear_sections_apply_all_gears_first():
    from gear_control.laws import gear_sections
    merged = gear_sections({'all_gears': {'a': 1.0, 'b': 2.0}, 'nose': {'b': 3.0}})
    assert merged == {'nose': {'a': 1.0, 'b': 3.0}, 'left_main': {'a': 1.0, 'b': 2.0},
                      'right_main': {'a': 1.0, 'b': 2.0}}
    assert gear_sections({'left_main': {'a': 1.0}}) == {'left_main': {'a': 1.0}}
    assert gear_sections(None) == {}
    with pytest.raises(ParameterError, match='tail: unknown section'):
        gear_sections({'tail': {}})
    with pytest.raises(ParameterError, match='nose: expected a mapping'):
        gear_sections({'nose': 3})
    spec = load_law('compensated-skyhook')
    p = spec.params({'all_gears': {'damping_fraction': 0.5}})
    assert [g.damping_fraction for g in spec.per_gear(p)] == [0.5] * 3
    assert p.nose.strut_damping_n_s_per_m == 1.43e5  # each gear's own default stays


def test_gear_sections_merge_nested_groups_key_by_key():
    from gear_control.laws import gear_sections
    merged = gear_sections({'all_gears': {'valve': {'gain_n_per_m2': 1.0e10}},
                            'nose': {'valve': {'spool_limit_m': 0.002}}})
    assert merged['nose'] == {'valve': {'gain_n_per_m2': 1.0e10, 'spool_limit_m': 0.002}}
    assert merged['left_main'] == {'valve': {'gain_n_per_m2': 1.0e10}}
    spec = load_law('compensated-skyhook')
    p = spec.params({'all_gears': {'valve': {'gain_n_per_m2': 1.0e10}},
                     'nose': {'valve': {'spool_limit_m': 0.002}}})
    assert p.nose.valve.gain_n_per_m2 == 1.0e10 and p.nose.valve.spool_limit_m == 0.002


class _RaisesInInit(HalfRate):
    """A law whose constructor fails."""

    def __init__(self, params, dt_s):
        raise KeyError('gain table')


class _RaisesInDefaults(HalfRate):
    """A law whose per-gear defaults fail."""

    @classmethod
    def default_params(cls, gear):
        """Fail."""
        raise RuntimeError('no table for ' + gear)


@dataclass(frozen=True)
class _NoDefaultParams(Params):
    """A field without a default."""

    gain: float


class _NeedsAValue(HalfRate):
    """A law whose Params has a field without a default."""

    Params = _NoDefaultParams


class _RaisesInBank(HalfRate):
    """A law whose bank fails."""

    @classmethod
    def bank(cls, params, dt_s, batch=None):
        """Fail."""
        raise ZeroDivisionError('batch')


@pytest.mark.parametrize('cls, needle', [
    (_RaisesInInit, "building the law raised KeyError: 'gain table'"),
    (_RaisesInDefaults, 'its default parameters for nose raised RuntimeError: no table for nose'),
    (_NeedsAValue, 'its default parameters for nose raised TypeError'),
    (_RaisesInBank, 'bank() raised ZeroDivisionError: batch'),
])
def test_a_users_class_that_fails_is_one_law_error(cls, needle):
    from gear_control.laws import LawSpec
    spec = LawSpec('mine:Law', cls)
    with pytest.raises(LawError) as info:
        spec.bank(spec.params(), DT, 2)
    assert needle in str(info.value) and '\n' not in str(info.value)


def test_law_summary_names_a_law_other_than_the_pid():
    from gear_control.laws import law_summary
    spec = load_law('skyhook')
    setup = LawSetup(spec, spec.params())
    assert law_summary(None) == {}
    assert law_summary(setup) == {'law': 'skyhook', 'law_params': setup.params.to_dict()}


class HalfRateTerms(HalfRate):
    """HalfRate that reports its last command and whether it was positive."""

    last = 0.0

    def update(self, sample):
        """Return the command; keep it."""
        self.last = super().update(sample)
        return self.last

    def terms(self):
        """Return the last command and a flag."""
        return {'demand_m': self.last, 'positive': self.last > 0}


def test_a_bank_of_laws_without_a_bank_stacks_their_terms():
    spec = load_law(f'{__name__}:HalfRateTerms')
    bank = spec.bank(spec.params({'nose': {'gain_m_per_m_per_s': 0.5}}), DT, batch=2)
    assert set(bank.terms()) == {'demand_m', 'positive'}
    rate = np.array([[1.0, -2.0, 3.0], [0.0, 4.0, -5.0]])
    out = bank.update(StrutSample(0, np.zeros((2, 3)), rate, np.zeros((2, 3))))
    terms = bank.terms()
    assert terms['demand_m'].shape == (2, 3)
    np.testing.assert_array_equal(terms['demand_m'], out)
    np.testing.assert_array_equal(terms['positive'], (out > 0).astype(float))
    one = spec.bank(spec.params(), DT, None)  # the central node's: shape (3,)
    one.update(StrutSample(0, np.zeros(3), np.array([1.0, 2.0, 3.0]), np.zeros(3)))
    np.testing.assert_allclose(one.terms()['demand_m'], [0.01, 0.02, 0.03])
    assert load_law(f'{__name__}:HalfRate').bank(load_law(f'{__name__}:HalfRate').params(),
                                                 DT, None).terms() == {}
