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


"""Tests of gear_hil.sim.law_tuning: a law's gains searched under a stability margin."""

from dataclasses import dataclass

from gear_control.errors import LawError
from gear_control.laws import LawSetup, LawSpec, load_law
from gear_control.skyhook import CompensatedSkyhookParams
from gear_hil.base.params import from_mapping, load_yaml, param, Params
from gear_hil.sim.law_tuning import PENALTY, rounded, tunable, tune_law, TuneResult
from gear_hil.sim.simulate import SimConfig
from gear_hil.sim.stability import law_stability
import pytest
from stand_in_laws import NeutralLaw  # test/support/
import yaml

CFG = from_mapping(SimConfig, {'duration_s': 4.0, 'settle_s': 1.0})
POOR = {'all_gears': {'damping_fraction': 0.1, 'skyhook_damping_n_s_per_m': 0.0}}


def test_the_search_improves_on_a_poor_start():
    spec = load_law('compensated-skyhook')
    res = tune_law(CFG, spec, POOR, seeds=2, max_evaluations=12)
    assert res.start == {'damping_fraction': 0.1, 'skyhook_damping_n_s_per_m': 0.0}
    assert res.evaluations <= 12 and res.stable
    assert res.best_value < res.start_value - 0.1  # at least 10 points of bounce better
    assert 0.0 <= res.best['damping_fraction'] <= 0.95
    for gear in spec.per_gear(res.setup.params):
        assert gear.damping_fraction == res.best['damping_fraction']
    assert res.setup.params.nose.strut_damping_n_s_per_m == 1.43e5  # the rest kept
    assert law_stability(CFG.plant, res.setup, CFG.controller, CFG.dt_s).stable


def test_the_centralised_lqr_improves_on_a_poor_start_with_one_set_of_gains():
    spec = load_law('lqr')
    poor = {'force_scale_fraction': 0.5, 'travel_scale_m': 0.01, 'gain_margin': 1.5}
    res = tune_law(CFG, spec, poor, seeds=2, max_evaluations=12)
    assert res.start['force_scale_fraction'] == 0.5 and res.start['travel_scale_m'] == 0.01
    assert res.evaluations <= 12 and res.stable
    assert res.best_value < res.start_value - 0.1
    for name, value in res.best.items():
        assert getattr(res.setup.params, name) == value
    assert res.setup.params.gain_margin == 1.5                  # the rest kept
    assert law_stability(CFG.plant, res.setup, CFG.controller, CFG.dt_s).stable
    again = spec.params(yaml.safe_load(res.yaml_block()))
    assert again.force_scale_fraction == rounded(res.best['force_scale_fraction'])


def test_an_unstable_start_is_left_for_a_stable_candidate(tmp_path):
    # The law models the valve at half its strength: cancelling 90 % of its model's
    # damping cancels 180 % of the strut's, unstable; the search must come back below 50 %.
    spec = load_law('compensated-skyhook')
    base = {'all_gears': {'damping_fraction': 0.9, 'skyhook_damping_n_s_per_m': 0.0,
                          'valve': {'gain_n_per_m2': 1.0e10}}}
    res = tune_law(CFG, spec, base, seeds=1, max_evaluations=12, valve_gain_margin=0.0)
    assert res.start_value >= PENALTY
    assert res.best_value < 1.0 and res.best['damping_fraction'] < 0.5
    assert res.setup.params.left_main.valve.gain_n_per_m2 == 1.0e10
    # The printed block is a --controller-params file of every parameter, the user's kept.
    (tmp_path / 'best.yaml').write_text(res.yaml_block())
    data = load_yaml(tmp_path / 'best.yaml')
    assert set(data) == {'nose', 'left_main', 'right_main'}
    for gear in data.values():
        assert gear['damping_fraction'] == pytest.approx(res.best['damping_fraction'], rel=1e-5)
        assert gear['valve']['gain_n_per_m2'] == 1.0e10
    assert spec.params(data).nose.strut_damping_n_s_per_m == 1.43e5  # a complete file


class _BadBounds(NeutralLaw):
    """Bounds the wrong way round."""

    Params = CompensatedSkyhookParams
    TUNABLE = {'damping_fraction': (1.0, 0.0)}


class _BeyondRange(_BadBounds):
    """Bounds beyond the parameter's own range (rho <= 1)."""

    TUNABLE = {'damping_fraction': (0.0, 1.5)}


class _Typo(_BadBounds):
    """A name that is no parameter."""

    TUNABLE = {'damping_fractoin': (0.0, 0.9)}


@pytest.mark.parametrize('cls, needle', [
    (NeutralLaw, 'declares no TUNABLE gains'),
    (_BadBounds, 'are not finite low < high'),
    (_BeyondRange, "within the parameter's range"),
    (_Typo, "TUNABLE 'damping_fractoin' is not a float parameter"),
])
def test_a_law_without_sound_tunable_gains_is_refused(cls, needle):
    with pytest.raises(LawError, match=needle):
        tunable(LawSpec('mine:Law', cls))


def _result(spec, params, best):
    return TuneResult(spec.name, 'bounce', 1, dict(best), dict(best), 1.0, 0.9, 1,
                      LawSetup(spec, params))


@pytest.mark.parametrize('value, text', [(25000.0, '25000.0'), (0.8125000000000001, '0.8125'),
                                         (1e-05, '1.0e-05'), (-2.0, '-2.0'),
                                         (123456789.0, '123457000.0')])
def test_the_printed_gains_are_double_literals_to_6_digits(value, text):
    spec = load_law('compensated-skyhook')
    block = _result(spec, spec.params(), {'skyhook_damping_n_s_per_m': value}).yaml_block()
    assert block.count(f'  skyhook_damping_n_s_per_m: {text}\n') == 3  # every gear


@dataclass(frozen=True)
class _MixedParams(Params):
    """Parameters of every type."""

    gain_n_s_per_m: float = param(1.0, 'tuned', unit='N s/m', min=0.0, max=10.0)
    offset_m: float = param(0.123456789, 'not tuned, more digits than the gains get', unit='m')
    taps: int = param(3, 'an integer', min=1)
    enabled: bool = param(True, 'a flag')
    mode: str = param('fast', 'a string')


class _Mixed(NeutralLaw):
    """A user's law with parameters of every type."""

    Params = _MixedParams
    TUNABLE = {'gain_n_s_per_m': (0.0, 10.0)}


def test_the_printed_file_keeps_every_other_parameter_as_given(tmp_path):
    spec = LawSpec('mine:Mixed', _Mixed)
    block = _result(spec, spec.params(), {'gain_n_s_per_m': 2.718281828}).yaml_block()
    (tmp_path / 'best.yaml').write_text(block)
    p = spec.params(load_yaml(tmp_path / 'best.yaml'))
    for gear in spec.per_gear(p):
        assert gear == _MixedParams(gain_n_s_per_m=2.71828)  # the rest exactly as given
