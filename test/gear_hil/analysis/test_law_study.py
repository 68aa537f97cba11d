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

"""Tests of gear_hil.analysis.law_study: every law, the robustness grid, the valve sizing."""

from dataclasses import fields, is_dataclass
from pathlib import Path

from gear_control.law import ValveModel
from gear_control.laws import LawSetup, load_law
from gear_hil.analysis import law_study
from gear_hil.analysis.law_study import (force_to_reach, LAG_AWARE, law_setup,
                                         law_study_units, LAWS, plant_valve_model,
                                         plant_variant, ROBUST_LAWS, robustness_grid,
                                         run_law_study, SIZING_SCENARIOS, SizingPoint,
                                         with_valve_models_scaled)
from gear_hil.analysis.study import run_study, scenario_config, SCENARIOS
from gear_hil.base.params import from_mapping, load_sections
from gear_hil.sim.simulate import SimConfig
from gear_hil.sim.stability import law_stability
import numpy as np
import pytest

CONFIG = Path(__file__).parents[3] / 'config' / 'controllers'
# Wk needs a sample rate above 200 Hz: dt 4 ms is the coarsest step the study takes.
TINY = {'mode': 'active', 'dt_s': 0.004, 'duration_s': 1.0, 'settle_s': 0.5}


def _valves(params, found=None):
    found = [] if found is None else found
    for f in fields(params):
        value = getattr(params, f.name)
        if isinstance(value, ValveModel):
            found.append(value)
        elif is_dataclass(value):
            _valves(value, found)
    return found


@pytest.mark.parametrize('name', LAWS[1:])
def test_each_law_runs_with_the_defaults_its_config_file_holds(name):
    spec = load_law(name)
    data = load_sections(CONFIG / f'{name}.yaml', spec.sections)
    assert law_setup(name).params == spec.params(data)
    assert law_setup('pid') is None  # the PID of the run's configuration


def test_lqr_lag_is_lqr_designed_for_the_plants_lag():
    lag = law_setup(LAG_AWARE, 0.01)
    assert lag.spec.law_class is load_law('lqr').law_class
    assert lag.params.valve_time_constant_s == 0.01
    assert law_setup(LAG_AWARE, 0.0).params == law_setup('lqr').params


@pytest.mark.parametrize('name', LAWS[1:])
def test_every_valve_model_of_a_law_is_scaled_and_nothing_else(name):
    law = law_setup(name)
    scaled = with_valve_models_scaled(law, 2.5)
    before, after = _valves(law.params), _valves(scaled.params)
    assert before and len(before) == len(after)
    for a, b in zip(before, after):
        assert b.gain_n_per_m2 == a.gain_n_per_m2 * 2.5
        assert (b.spool_limit_m, b.force_sign) == (a.spool_limit_m, a.force_sign)
    assert with_valve_models_scaled(scaled, 1 / 2.5).params.to_dict().keys() == \
        law.params.to_dict().keys()
    assert isinstance(scaled, LawSetup) and scaled.spec is law.spec
    assert with_valve_models_scaled(None, 2.0) is None


def test_the_laws_model_the_plants_valve_when_it_is_not_the_default():
    base = from_mapping(SimConfig, TINY)
    assert plant_valve_model(base) is None                  # the laws' defaults model it
    act = base.plant.actuator
    other = base.replace(plant=base.plant.replace(actuator=act.replace(
        force_gain_n_s2_per_m6=2.0 * act.force_gain_n_s2_per_m6, spool_limit_m=0.0015)))
    valve = plant_valve_model(other)
    assert valve.gain_n_per_m2 == pytest.approx(2.0 * act.force_per_spool_squared_n_per_m2)
    assert valve.spool_limit_m == 0.0015 and valve.force_sign == act.force_sign
    assert valve.max_force_n == pytest.approx(other.plant.actuator.max_force_n)
    for name in LAWS[1:]:
        assert set(_valves(law_setup(name, valve=valve).params)) == {valve}
    assert law_setup(LAG_AWARE, 0.01, valve).params.valve_time_constant_s == 0.01


def test_a_plant_variant_scales_the_valve_gain_and_sets_lag_and_delay():
    base = from_mapping(SimConfig, TINY)
    act = base.plant.actuator
    var = plant_variant(base, 1.2, 0.01, 0.002).plant.actuator
    assert var.force_gain_n_s2_per_m6 == pytest.approx(1.2 * act.force_gain_n_s2_per_m6)
    assert var.max_force_n == pytest.approx(1.2 * act.max_force_n)
    assert (var.valve_time_constant_s, var.transport_delay_s) == (0.01, 0.002)
    same = plant_variant(base).plant.actuator
    assert same == act


def _points(reductions, forces=(10e3, 20e3, 30e3, 40e3)):
    return tuple(SizingPoint('x', SCENARIOS[0], f, None if r is None else np.array([r, r]))
                 for f, r in zip(forces, reductions))


def test_force_to_reach_interpolates_between_grid_points():
    assert force_to_reach(_points((10.0, 30.0, 50.0, 70.0)), 40.0) == pytest.approx(25e3)
    assert force_to_reach(_points((10.0, 30.0, 50.0, 70.0)), 50.0) == pytest.approx(30e3)
    assert force_to_reach(_points((60.0, 70.0, 80.0, 90.0)), 54.9) == 10e3  # the first
    assert force_to_reach(_points((10.0, 20.0, 30.0, 40.0)), 54.9) is None
    # A diverged point is skipped: between the neighbours that ran.
    assert force_to_reach(_points((10.0, None, 50.0, 70.0)), 30.0) == pytest.approx(20e3)


@pytest.fixture(scope='module')
def tiny():
    base = from_mapping(SimConfig, TINY)
    study = run_study(base, 2, ride=True)
    ticks = []
    return study, run_law_study(study, lambda: ticks.append(1)), ticks


def test_the_laws_study_counts_its_progress_and_runs_every_part(tiny):
    study, laws, ticks = tiny
    assert len(ticks) == law_study_units()
    assert [s.scenario for s in laws.scenarios] == list(SCENARIOS)
    assert all(tuple(s.laws) == LAWS for s in laws.scenarios)
    assert [(c.law, c.gain_factor, c.lag_s, c.delay_s) for c in laws.robustness] == \
        list(robustness_grid())
    assert {c.law for c in laws.robustness} == set(ROBUST_LAWS)
    assert {(p.law, p.scenario) for p in laws.sizing} == \
        {(law, s) for law in LAWS for s in SIZING_SCENARIOS}
    assert laws.base_force_n == study.base.plant.actuator.max_force_n
    assert laws.valve_model is None


def test_the_pid_and_the_passive_runs_are_the_paper_studys(tiny):
    study, laws, _ = tiny
    for paper, ours in zip(study.scenarios, laws.scenarios):
        assert ours.laws['pid'] is paper.active and ours.passive is paper.passive
        for law in LAWS[1:]:
            stats = ours.laws[law]
            assert stats.wk_bounce_m_per_s2.shape == (2,) and stats.at_limit is not None
            np.testing.assert_array_equal(
                ours.reduction(law, 'wk_bounce'),
                100.0 * (1.0 - stats.wk_bounce_m_per_s2 / paper.passive.wk_bounce_m_per_s2))


def test_the_nominal_plant_of_the_grid_is_the_scenarios_own_run(tiny):
    # Valve as modelled, no lag, no delay: the same configuration as grade D, 18 m/s, so the
    # same numbers bit for bit (and lqr-lag is lqr there).
    _, laws, _ = tiny
    d = laws.scenario('D')
    for law in ROBUST_LAWS:
        cell = laws.cell(law, 1.0, 0.0, 0.0)
        same = 'lqr' if law == LAG_AWARE else law
        np.testing.assert_array_equal(cell.bounce_reduction, d.reduction(same, 'bounce_accel'))


def test_each_cell_carries_the_linearised_loops_verdict(tiny):
    study, laws, _ = tiny
    d18 = scenario_config(study.base, SCENARIOS[0], 'active')
    for law, k, lag, delay in ((LAWS[2], 1.2, 0.01, 0.0), ('pid', 1.0, 0.0, 0.0)):
        config = plant_variant(d18, k, lag, delay)
        check = law_stability(config.plant, law_setup(law, lag), config.controller,
                              config.dt_s)
        cell = laws.cell(law, k, lag, delay)
        assert cell.linear_stable is check.stable
        assert cell.spectral_radius == float(np.max(check.spectral_radius))
    # The paper's PID is linearly unstable about neutral (docs/model.md, "Proof (f)").
    assert laws.cell('pid', 1.0, 0.0, 0.0).linear_stable is False


def test_a_sizing_point_at_the_default_force_is_the_scenarios_own_run(tiny, monkeypatch):
    # The valve scaled by exactly 1 (and each law's model with it) is the default run.
    study, laws, _ = tiny
    monkeypatch.setattr(law_study, 'SIZING_FORCES_N', (laws.base_force_n,))
    monkeypatch.setattr(law_study, 'robustness_grid', lambda: ())  # not what this tests
    again = run_law_study(study)
    for point in again.sizing:
        np.testing.assert_array_equal(
            point.bounce_reduction,
            again.scenario(point.scenario.grade).reduction(point.law, 'bounce_accel'))


def test_a_stronger_valve_lets_the_compensating_law_do_more(tiny):
    # At grade D, 18 m/s the 20 kN valve saturates compensated-skyhook (about 60 % of the
    # time on the main gear): more force at full travel can only cut more of the damping.
    _, laws, _ = tiny
    curve = [float(np.mean(p.bounce_reduction)) for p in laws.curve(LAWS[2], 'D')]
    assert curve == sorted(curve) and curve[-1] > curve[0] + 5.0


def test_a_study_without_the_ride_is_refused():
    study = run_study(from_mapping(SimConfig, TINY), 1)
    with pytest.raises(ValueError, match='ride=True'):
        run_law_study(study)
