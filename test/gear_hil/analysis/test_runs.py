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

"""Tests of gear_hil.analysis.runs: the runs a report reads, simulates and compares."""

from pathlib import Path

from gear_hil.analysis.runs import (analysed, comparability, read_recording, ReportError,
                                    ReportOptions, SIGNAL_OUTPUTS, simulated_run)
from gear_hil.analysis.signals import Run, Signal
from gear_hil.base.errors import ParameterError
from gear_hil.base.params import from_mapping
from gear_hil.sim.simulate import SimConfig, simulate
import numpy as np
import pytest


def test_simulated_run_equals_its_recording(runs):
    # The figures of `gear-hil paper` come from simulated_run; a report of the recorded
    # file sees the same stamps, values and configuration.
    cfg = from_mapping(SimConfig, {'mode': 'active', 'dt_s': 0.005, 'duration_s': 3.0,
                                   'settle_s': 1.0, 'runway': {'seed': 0}})
    result = simulate(cfg, keep=True)
    sim, rec = simulated_run(cfg, result), read_recording(runs['active'])
    for name, output in SIGNAL_OUTPUTS.items():
        np.testing.assert_array_equal(sim[name].stamp_ns, rec[name].stamp_ns)
        np.testing.assert_array_equal(sim[name].values, rec[name].values)
        np.testing.assert_array_equal(sim[name].values, result.signals[output])
        assert sim[name].unit == rec[name].unit
    assert dict(sim.config) == cfg.to_dict() and rec.config['mode'] == 'active'
    assert rec.config['runway']['seed'] == 0
    a, b = analysed(sim, 1.0), analysed(rec, 1.0)
    assert a.n_samples == b.n_samples == 600 and a.dt_s == pytest.approx(0.005)
    assert b.duration_s == pytest.approx(3.0)
    np.testing.assert_array_equal(a.stats.stats['bounce_accel'].psd,
                                  b.stats.stats['bounce_accel'].psd)
    with pytest.raises(ValueError, match='keep=True'):
        simulated_run(cfg, simulate(cfg))


def _rec(name, dt=0.01, n=100, config=None):
    stamp = np.rint(np.arange(n) * dt * 1e9).astype(np.int64)
    sig = {'bounce_accel': Signal('bounce_accel', 'm/s^2', stamp, np.zeros(n))}
    return Run(Path(name), sig, {}, {}, config, True, {})


def test_comparability_names_every_difference():
    rw = {'grade': 'D', 'speed_m_per_s': 18.0, 'seed': 0}
    p = _rec('p.mcap', config={'mode': 'passive', 'runway': rw})
    a = _rec('a.mcap', config={'mode': 'active', 'runway': rw})
    assert comparability(p, a) == ()
    other = _rec('b.mcap', dt=0.02, n=50, config={'mode': 'passive',
                                                  'runway': {**rw, 'seed': 1, 'grade': 'C'}})
    problems = comparability(p, other)
    assert 'dt 10 ms vs 20 ms' in problems
    assert 'runway seed 0 vs 1' in problems and 'runway grade D vs C' in problems
    assert 'the --active recording is a passive run' in problems
    assert any('duration' in x for x in problems)
    assert any('no gear_hil run configuration' in x for x in comparability(p, _rec('x.mcap')))


def test_options_are_checked():
    with pytest.raises(ParameterError):
        ReportOptions(window_s=0.0)
    with pytest.raises(ParameterError):
        ReportOptions(settle_s=-1.0)
    with pytest.raises(ReportError, match='leaves fewer than two'):
        analysed(_rec('short.mcap', n=100), 0.995)


def test_read_recording_errors_name_the_file(tmp_path):
    with pytest.raises(ReportError, match='missing.mcap: no such file'):
        read_recording(tmp_path / 'missing.mcap')
