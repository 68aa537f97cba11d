"""Tests of gear_hil.analysis.report: the table, the analysis of each file, comparability."""

from pathlib import Path

import numpy as np
import pytest

from gear_hil.analysis.signals import Run, Signal, analyze, load, rms_table
from gear_hil.base.errors import ParameterError
from gear_hil.nodes.export import write_offline_mcap
from gear_hil.base.params import from_mapping
from gear_hil.analysis.report import (SIGNAL_OUTPUTS, ReportError, ReportOptions, TableRow,
                                      analysed, comparability, comparison_table, read_recording,
                                      recording_table, reduction_pct, simulated_run)
from gear_hil.analysis.rows import ROWS, get as _get
from gear_hil.sim.simulate import SimConfig, simulate


def _record(path, mode, seed=0):
    cfg = from_mapping(SimConfig, {'mode': mode, 'dt_s': 0.005, 'duration_s': 3.0,
                                   'settle_s': 1.0, 'runway': {'seed': seed}})
    write_offline_mcap(path, cfg, simulate(cfg, keep=True))
    return path


@pytest.fixture(scope='module')
def runs(tmp_path_factory):
    """A passive and an active recording of the same runway."""
    d = tmp_path_factory.mktemp('report')
    passive, active = _record(d / 'passive.mcap', 'passive'), _record(d / 'active.mcap', 'active')
    return {'dir': d, 'passive': passive, 'active': active}


def test_table_is_the_analysis_of_each_file(runs):
    # One decode per file: the table's RMS are gear_hil.analysis.signals's statistics of that
    # file (what `gear-hil analyze --settle 1` reports), and agree with rms_table.
    table = recording_table(analysed(read_recording(runs['passive']), 1.0),
                            analysed(read_recording(runs['active']), 1.0))
    ref = {m: analyze(load(runs[m]), settle_s=1.0) for m in ('passive', 'active')}
    assert [r.key for r in table] == [k for k, _, _ in ROWS]
    for row in table:
        assert row.passive == ref['passive'].stats[row.key].rms, row.key
        assert row.active == ref['active'].stats[row.key].rms, row.key
        assert row.passive == pytest.approx(_get(rms_table(runs['passive'], 1.0), row.key),
                                            rel=1e-12)


def test_reduction_formula_by_hand():
    row = comparison_table({'bounce_accel': 2.0, 'pitch_accel': 1.0, 'roll_accel': 1.0,
                            'bounce_disp': 1.0, 'pitch_disp': 1.0, 'roll_disp': 1.0,
                            'strut_travel': {'nose': 1.0, 'left_main': 4.0, 'right_main': 1.0}},
                           {'bounce_accel': 0.5, 'pitch_accel': 1.0, 'roll_accel': 3.0,
                            'bounce_disp': 1.0, 'pitch_disp': 1.0, 'roll_disp': 1.0,
                            'strut_travel': {'nose': 1.0, 'left_main': 1.0, 'right_main': 1.0}})
    by_key = {r.key: r for r in row}
    assert by_key['bounce_accel'].reduction_pct == 75.0          # 100 (1 - 0.5 / 2)
    assert by_key['roll_accel'].reduction_pct == -200.0          # tripled: an increase
    assert by_key['strut_travel.left_main'].reduction_pct == 75.0
    assert np.isnan(TableRow('x', 'x', 'm', 0.0, 1.0).reduction_pct)
    np.testing.assert_allclose(reduction_pct([1.0, 2.0], [0.5, 3.0]), [50.0, -50.0])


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
