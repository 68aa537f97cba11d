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

"""Tests of gear_control.state: a controller's published terms after each decision (pure)."""

import math

from gear_control.central import CentralSafety
from gear_control.errors import LawError
from gear_control.laws import load_law
from gear_control.params import ControllerParams
from gear_control.pid import PID_TERMS, PidLaw
from gear_control.safety import SafeController, SafetyParams
from gear_control.skyhook import TERMS as SKYHOOK_TERMS
from gear_control.state import ControllerState, SAFETY_TERMS
from gear_hil.sim.lqr import TERMS as LQR_TERMS
import pytest
from stand_in_laws import NeutralLaw  # test/support/

DT = 0.001
MS = 1_000_000


class NoTerms:
    """A user's law with no terms(): the topic carries what the safety layer knows."""

    needs_imu = False

    def reset(self):
        """Nothing to clear."""

    def update(self, sample):
        """Push the valve hard one way."""
        return 5e-3 * (1.0 if sample.stroke_m > 0 else 0.2)


class BrokenTerms(NoTerms):
    """A law whose terms() raises."""

    def terms(self):
        """Fail."""
        raise RuntimeError('no terms today')


def _safe(law, limit=1e-3, passive=False):
    return SafeController(law, SafetyParams(), dt_s=DT, limit_m=limit, passive=passive)


def test_the_pids_state_is_its_terms_then_the_safety_layers():
    safe = _safe(PidLaw(ControllerParams().left_main, DT))
    state = ControllerState(safe)
    assert state.names == PID_TERMS + SAFETY_TERMS  # the PID says 'saturated' itself
    d = safe.sample(0, 2e-3, 0.0, 0, 0.0)
    v = dict(zip(state.names, state.values(d)))
    t = safe.law.terms()
    assert v['error_m'] == -2e-3 and v['p_term_m'] == t['p_term_m'] and v['reference_m'] == 0.0
    assert v['command_m'] == d.command_m and v['safe_position'] == 0.0
    assert v['saturated'] == float(t['saturated'])
    assert all(isinstance(x, float) for x in v.values())


@pytest.mark.parametrize('name, terms', [('skyhook', SKYHOOK_TERMS),
                                         ('compensated-skyhook', SKYHOOK_TERMS)])
def test_a_built_in_laws_state_names_are_its_terms(name, terms):
    spec = load_law(name)
    law = spec.construct(spec.params().nose, DT, 'nose')
    safe = _safe(law)
    state = ControllerState(safe)
    assert state.names == terms + SAFETY_TERMS
    d = safe.sample(0, 1e-3, 0.05, 0, 0.0, 0.3)
    values = state.values(d)
    assert values[:len(terms)] == tuple(float(law.terms()[n]) for n in terms)
    assert values[len(terms):] == (d.command_m, 0.0)


def test_a_central_laws_state_is_each_gears_element_of_its_terms():
    spec = load_law('lqr')
    central = CentralSafety(spec.bank(spec.params(), DT, None), SafetyParams(), dt_s=DT,
                            limit_m=1e-3)
    states = [ControllerState(g) for g in central.gears]
    assert all(s.names == LQR_TERMS + SAFETY_TERMS for s in states)
    decisions = central.sample(0, [(1e-3 * i, 0.01, 0.0, 0.0) for i in range(3)], 0)
    terms = central.bank.terms()
    for i, (d, s) in enumerate(zip(decisions, states)):
        v = dict(zip(s.names, s.values(d)))
        assert v['force_demand_n'] == float(terms['force_demand_n'][i])
        assert v['command_m'] == d.command_m and v['safe_position'] == 0.0


def test_a_law_without_terms_gets_command_safe_position_and_saturated_at_the_limit():
    for law in (NoTerms(), BrokenTerms()):
        safe = _safe(law, limit=1e-3)
        state = ControllerState(safe)
        assert state.names == ('command_m', 'safe_position', 'saturated')
        assert state.values(safe.sample(0, 1e-3, 0.0, 0)) == (1e-3, 0.0, 1.0)   # clipped
        assert state.values(safe.sample(MS, -1e-3, 0.0, 0)) == (1e-3, 0.0, 1.0)  # 5e-3 * 0.2
    safe = _safe(NoTerms(), limit=2e-3)
    state = ControllerState(safe)
    assert state.values(safe.sample(0, -1e-3, 0.0, 0)) == (1e-3, 0.0, 0.0)  # within


def test_the_stand_in_law_reports_its_output():
    safe = _safe(NeutralLaw(None, DT))
    state = ControllerState(safe)
    assert state.names == ('output_m',) + SAFETY_TERMS + ('saturated',)
    assert state.values(safe.sample(0, 0.0, 0.0, 0)) == (0.0, 0.0, 0.0, 0.0)


def test_when_the_safety_layer_decides_the_laws_terms_are_nan():
    safe = _safe(PidLaw(ControllerParams().nose, DT))
    state = ControllerState(safe)
    n = len(PID_TERMS)
    good = state.values(safe.sample(0, 1e-3, 0.0, 0))
    assert all(math.isfinite(x) for x in good)
    bad = state.values(safe.sample(MS, math.nan, 0.0, 0))  # a bad sample: the safe position
    assert all(math.isnan(x) for x in bad[:n]) and bad[n:] == (0.0, 1.0)
    recovering = state.values(safe.sample(2 * MS, 1e-3, 0.0, 0))  # not yet resumed
    assert all(math.isnan(x) for x in recovering[:n]) and recovering[n:] == (0.0, 1.0)
    passive = _safe(PidLaw(ControllerParams().nose, DT), passive=True)
    pstate = ControllerState(passive)
    v = pstate.values(passive.sample(0, 1e-3, 0.0, 0))
    assert all(math.isnan(x) for x in v[:n]) and v[n:] == (0.0, 1.0)


def test_values_are_pure_the_same_decision_gives_the_same_values():
    safe = _safe(PidLaw(ControllerParams().nose, DT))
    state = ControllerState(safe)
    d = safe.sample(0, 1e-3, 0.0, 0)
    assert state.values(d) == state.values(d)
    assert safe.law.pid.output_m == d.command_m  # asking changed nothing


class Named(NoTerms):
    """A law whose terms are the names given."""

    def __init__(self, terms):
        self._terms = terms

    def terms(self):
        """Return the terms given."""
        return self._terms


@pytest.mark.parametrize('terms, needle', [
    ({'force_n': 1.0, 'command_m': 0.0}, "a term 'command_m', a name the safety layer"),
    ({'safe_position': 0.0}, "a term 'safe_position', a name the safety layer"),
    ({1: 0.0, '1': 0.0}, "two terms '1'"),
])
def test_a_law_naming_a_term_as_the_safety_layer_or_twice_is_refused_at_start(terms, needle):
    with pytest.raises(LawError) as info:
        ControllerState(_safe(Named(terms)))
    assert needle in str(info.value) and '\n' not in str(info.value)
    assert info.value.field == 'controller'  # a ParameterError too: a node's one line, exit 2
    # saturated is the law's to give (the PID's flag replaces the safety layer's)
    assert ControllerState(_safe(Named({'saturated': True}))).names == (
        ('saturated',) + SAFETY_TERMS)
