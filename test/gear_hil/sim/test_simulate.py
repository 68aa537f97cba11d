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

"""Tests of gear_hil.sim.simulate: the documented step order, chunking, batches, statistics."""

from gear_control import DiscretePid
from gear_hil.base.errors import ParameterError
from gear_hil.base.params import from_mapping
from gear_hil.sim.simulate import CHUNK_STEPS, SimConfig, simulate
from gear_sim import AirframePlant, OUTPUTS
import numpy as np
import pytest
from runway_gen import RunwayGenerator


def _cfg(**kw):
    base = {'duration_s': 5.0, 'settle_s': 1.0}
    base.update(kw)
    return from_mapping(SimConfig, base)


def test_active_run_follows_the_documented_step_order():
    # Sample s(t_k), run the PID, hold l_k over [t_k, t_k + dt): written out by hand.
    cfg = _cfg(duration_s=4.5, settle_s=0.5, mode='active')
    res = simulate(cfg, keep=True)
    n = cfg.n_steps
    runway = RunwayGenerator(cfg.runway, cfg.dt_s, cfg.plant.airframe.wheelbase_m)
    block = runway.generate(n)
    plant = AirframePlant(cfg.plant, cfg.dt_s)
    c = cfg.controller
    pids = [DiscretePid(p, cfg.dt_s) for p in (c.nose, c.left_main, c.right_main)]
    rows = np.empty((n, res.rows.shape[-1]))
    for k in range(n):
        s = plant.strut()[0]
        cmd = np.array([pid.update(s[i]) for i, pid in enumerate(pids)])
        plant.step(cmd, block.elevation_m[k], block.rate_m_per_s[k], record=rows[k])
    np.testing.assert_allclose(res.rows, rows, rtol=1e-12, atol=1e-18)
    assert n > CHUNK_STEPS  # the run crosses a chunk boundary
    sig = plant.outputs(rows[cfg.settle_steps:])
    assert res.rms()['bounce_accel'] == pytest.approx(
        np.sqrt(np.mean(sig['bounce_accel_m_per_s2'] ** 2)), rel=1e-12)
    assert res.rms()['strut_travel']['left_main'] == pytest.approx(
        np.sqrt(np.mean(sig['left_main_strut_m'] ** 2)), rel=1e-12)
    assert np.any(res.valve_command_m != 0.0)


def test_passive_mode_keeps_the_valves_neutral():
    res = simulate(_cfg(mode='passive'), keep=True)
    assert np.all(res.valve_command_m == 0.0)
    assert np.all(res.signals['nose_active_force_n'] == 0.0)
    assert res.rms()['active_force']['right_main'] == 0.0


def test_batch_member_equals_the_single_run_with_its_seed():
    cfg = _cfg(mode='active', runway={'seed': 3})
    batch = simulate(cfg, batch=3)
    for i in range(3):
        single = simulate(_cfg(mode='active', runway={'seed': 3 + i}))
        np.testing.assert_allclose(batch.moments.rms[i], single.moments.rms, rtol=1e-10)


def test_same_seed_same_result_and_another_seed_differs():
    a, b = simulate(_cfg()).rms(), simulate(_cfg()).rms()
    c = simulate(_cfg(runway={'seed': 1})).rms()
    assert a == b
    assert a['bounce_accel'] != c['bounce_accel']


def test_statistics_skip_the_settling_time():
    cfg = _cfg(duration_s=3.0, settle_s=2.0)
    res = simulate(cfg, keep=True)
    assert res.moments.count == cfg.n_steps - cfg.settle_steps
    tail = res.signals.values[cfg.settle_steps:]
    np.testing.assert_allclose(res.moments.rms, np.sqrt(np.mean(tail ** 2, axis=0)), rtol=1e-12)
    assert res.moments.rms.shape == (len(OUTPUTS),)


def test_progress_is_reported_per_chunk():
    seen = []
    simulate(_cfg(duration_s=10.0), progress=lambda d, t: seen.append((d, t)))
    assert seen[-1] == (10000, 10000)
    assert [d for d, _ in seen] == sorted(d for d, _ in seen) and len(seen) == 3


def test_signals_need_keep():
    with pytest.raises(ValueError, match='keep=True'):
        simulate(_cfg(duration_s=1.5)).signals


def test_settle_must_be_below_duration():
    with pytest.raises(ParameterError, match='settle_s'):
        _cfg(duration_s=2.0, settle_s=2.0)
