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

"""Tests of gear_hil.analysis.study: the per-seed statistics of the paper study."""

from gear_hil.analysis.iso2631 import comfort, WK
from gear_hil.analysis.law_study import law_setup
from gear_hil.analysis.study import (FACTORS, ModeStats, run_mode, run_study, SCENARIOS, SWEEP,
                                     wk_bounce_rms)
from gear_hil.base.params import from_mapping
from gear_hil.sim.simulate import SimConfig, simulate
import numpy as np
import pytest


def test_mode_stats_check_shapes():
    with pytest.raises(ValueError):
        ModeStats({}, {'nose': np.zeros(2), 'left_main': np.zeros(3)})


def test_valve_at_limit_share_counts_clipped_commands_after_settling():
    cfg = from_mapping(SimConfig, {'mode': 'active', 'dt_s': 0.005, 'duration_s': 2.0,
                                   'settle_s': 1.0})
    share = run_mode(cfg, 2, at_limit=True).at_limit
    res = simulate(cfg, batch=2, keep=True)
    cmd = np.abs(res.valve_command_m[cfg.settle_steps:])        # (steps, seed, gear)
    for i, g in enumerate(('nose', 'left_main', 'right_main')):
        limit = min(getattr(cfg.controller, g).output_limit_m,
                    cfg.plant.actuator.spool_limit_m)
        by_hand = (cmd[:, :, i] >= limit * (1 - 1e-12)).sum(axis=0) / cmd.shape[0]
        np.testing.assert_allclose(share[g], by_hand, rtol=0, atol=0)
        assert ((0.0 <= share[g]) & (share[g] <= 1.0)).all()
    assert run_mode(cfg, 2).at_limit is None  # only measured when asked (active runs)


def test_the_study_runs_every_scenario_and_sweep_point_and_counts_its_progress():
    base = from_mapping(SimConfig, {'mode': 'active', 'dt_s': 0.005, 'duration_s': 1.0,
                                    'settle_s': 0.5})
    calls = []
    study = run_study(base, 1, lambda done, total: calls.append((done, total)), extra_units=3)
    assert [r.scenario for r in study.scenarios] == list(SCENARIOS)
    assert [(c.constant, c.factor) for c in study.sensitivity] == \
        [(k, f) for k in SWEEP for f in FACTORS]
    runs = 2 * len(SCENARIOS) + len(SWEEP) * (len(FACTORS) - 1)
    assert calls == [(i, runs + 3) for i in range(1, runs + 1)]
    # The x1 point of every constant is the scenario's own active run, not simulated again.
    d18 = study.scenario('D')
    assert all(c.active is d18.active for c in study.sensitivity if c.factor == 1.0)
    assert study.scenario('B').scenario.label == 'grade B, 5 m/s'


def test_a_ride_run_measures_wk_and_the_active_forces():
    cfg = from_mapping(SimConfig, {'mode': 'active', 'dt_s': 0.004, 'duration_s': 2.0,
                                   'settle_s': 1.0})
    law = law_setup('compensated-skyhook')
    stats = run_mode(cfg, 2, at_limit=True, law=law, ride=True)
    res = simulate(cfg, batch=2, keep=True, law=law)
    accel = res.signals['bounce_accel_m_per_s2']
    by_hand = [comfort(accel[:, i], 250.0, WK, skip=cfg.settle_steps).rms for i in range(2)]
    np.testing.assert_array_equal(stats.wk_bounce_m_per_s2, by_hand)
    np.testing.assert_array_equal(wk_bounce_rms(res), by_hand)
    after = slice(cfg.settle_steps, None)
    for g in ('nose', 'left_main', 'right_main'):
        q = res.signals[f'{g}_active_force_n'][after]
        np.testing.assert_allclose(stats.force_rms_n[g], np.sqrt((q ** 2).mean(axis=0)),
                                   rtol=1e-12)
        np.testing.assert_allclose(stats.peak_force_n[g], np.abs(q).max(axis=0), rtol=1e-12)
    # A law's commands are clipped to the spool travel, which is then its limit.
    cmd = np.abs(res.valve_command_m[after])
    limit = cfg.plant.actuator.spool_limit_m * (1 - 1e-12)
    np.testing.assert_array_equal(stats.at_limit['left_main'],
                                  (cmd[:, :, 1] >= limit).mean(axis=0))
    assert stats.at_limit['left_main'].max() > 0.0
    single = run_mode(cfg, 1, ride=True)                   # one seed: arrays of shape (1,)
    assert single.wk_bounce_m_per_s2.shape == (1,) and single.at_limit is None
