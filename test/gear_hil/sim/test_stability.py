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

"""Proof (f): the closed-loop check of the active gear, and what it predicts.

The check is exact for each linearisation: it is compared with a step-by-step simulation of
the same linear loop. With the paper's gains it finds the loop stable at large valve
amplitudes and unstable in a band near neutral (where dQ/dl -> 0), which predicts a small
sustained oscillation; the nonlinear simulation shows it, bounded, in the band.
"""

from gear_control import ControllerParams, DiscretePid
from gear_control.law import CentralisedLinearLaw, StrutSample
from gear_control.laws import LawSetup, LawSpec, load_law
from gear_hil.base.steps import step_time_ns
from gear_hil.sim.stability import (closed_loop_matrix, law_stability, loop_matrix,
                                    LoopStability, stability_sweep)
from gear_sim import ActuatorParams, AirframePlant, PlantParams
import numpy as np
import pytest
from stand_in_laws import NeutralLaw  # test/support/

DT = 0.001
P, C = PlantParams(), ControllerParams()


@pytest.mark.parametrize('actuator', [ActuatorParams(),
                                      ActuatorParams(valve_time_constant_s=0.004),
                                      ActuatorParams(transport_delay_s=0.003)])
def test_closed_loop_matrix_equals_stepping_the_linearised_loop(actuator):
    # The valve law replaced by its tangent Q = slope * l; plant, PIDs and valve chain
    # stepped one by one, compared with powers of the closed-loop matrix.
    plant_p = PlantParams(actuator=actuator)
    wide = ControllerParams(**{g: getattr(C, g).replace(output_limit_m=1.0)
                               for g in ('nose', 'left_main', 'right_main')})
    slope = -2.0 * actuator.force_per_spool_squared_n_per_m2 * 5e-4
    f = closed_loop_matrix(plant_p, wide, DT, slope)
    plant = AirframePlant(plant_p, DT)
    pid = DiscretePid.bank(wide, DT)
    nd = int(round(actuator.transport_delay_s / DT))
    tau = actuator.valve_time_constant_s
    queue = [np.zeros(3)] * nd
    spool = np.zeros(3)
    x = np.zeros(12)
    x[0], x[2] = 1e-3, 1e-4
    e0 = -(plant._g @ x[:6])
    z = np.zeros(f.shape[0])
    z[:12] = x
    for i in range(3):  # PID state before its first update: I = 0, w = -c e_0 (no kick)
        a, b, _, _ = pid.linear_state_space(i)
        z[12 + 2 * i + 1] = b[1, 0] / (1.0 - a[1, 1]) * e0[i]
    by_hand, by_matrix = [], []
    for _ in range(300):
        cmd = pid.update(plant._g @ x[:6])
        queue.append(cmd)
        cmd = queue.pop(0)
        if tau > 0.0:
            lag = np.exp(-DT / tau)
            mean = cmd + tau / DT * (1.0 - lag) * (spool - cmd)
            spool = cmd + lag * (spool - cmd)
            cmd = mean
        x = plant.model.ad @ x + plant.model.bd[:, 6:9] @ (slope * cmd)
        z = f @ z
        by_hand.append(x)
        by_matrix.append(z[:12])
    by_hand = np.array(by_hand)
    np.testing.assert_allclose(np.array(by_matrix), by_hand, rtol=0,
                               atol=1e-9 * np.abs(by_hand).max())


def test_paper_gains_are_stable_at_large_valve_amplitude_only():
    rep = stability_sweep(P, C, DT, n=40)
    big = rep.spool_m >= 0.25e-3
    assert np.all(rep.spectral_radius[big] < 1.0)
    assert np.any(rep.spectral_radius[~big] > 1.0)
    assert not rep.stable
    spool, rho = rep.worst
    assert spool < 0.25e-3 and 1.0 < rho < 1.01


def test_reversed_porting_is_unstable_everywhere():
    rep = stability_sweep(PlantParams(actuator=ActuatorParams(force_sign=1.0)), C, DT, n=20)
    assert np.all(rep.spectral_radius > 1.0)


def test_the_predicted_small_oscillation_is_bounded_and_sustained():
    # No runway, a 10 mm bounce offset: the loop does not settle to neutral but stays in a
    # small bounded oscillation whose valve amplitude lies in the unstable band.
    plant = AirframePlant(P, DT)
    pid = DiscretePid.bank(C, DT)
    x0 = np.zeros(12)
    x0[0] = 0.01
    plant.reset(x0)
    zero = np.zeros(3)
    spool = []
    strut = []
    for k in range(60000):
        s = plant.strut()[0]
        cmd = pid.update(s)
        plant.step(cmd, zero, zero)
        if k >= 40000:
            spool.append(cmd.copy())
            strut.append(s.copy())
    spool, strut = np.abs(np.array(spool)), np.abs(np.array(strut))
    assert 1e-6 < strut[:, 1].max() < 1e-4       # tens of micrometres of main-strut travel
    # A sinusoid of amplitude A through l|l| has the equivalent gain (8 / 3 pi) K A, i.e.
    # the tangent slope at l0 = (4 / 3 pi) A: the oscillation sits where the band ends.
    rep = stability_sweep(P, C, DT, n=80)
    edge = rep.spool_m[rep.spectral_radius > 1.0].max()
    assert 0.5 < spool[:, 1].max() * 4.0 / (3.0 * np.pi) / edge < 1.5
    first, last = strut[:5000, 1].max(), strut[-5000:, 1].max()
    assert last == pytest.approx(first, rel=0.2)  # neither decaying nor growing


def _law(name, data=None):
    spec = load_law(name)
    return LawSetup(spec, spec.params(data))


def test_the_pids_sweep_through_any_law_is_the_pids():
    rep = stability_sweep(P, C, DT, n=30)
    loop = law_stability(P, None, C, DT, n=30)
    assert loop.law == 'pid'
    np.testing.assert_allclose(loop.spectral_radius, rep.spectral_radius, rtol=1e-12)
    as_law = law_stability(P, _law('pid'), C, DT, n=30)
    np.testing.assert_array_equal(as_law.spectral_radius, loop.spectral_radius)
    assert not loop.stable and 'UNSTABLE for loop gains' in loop.describe()


@pytest.mark.parametrize('actuator', [ActuatorParams(spool_limit_m=0.05),
                                      ActuatorParams(spool_limit_m=0.05,
                                                     transport_delay_s=0.002,
                                                     force_gain_n_s2_per_m6=6.96e9)])
def test_a_force_laws_loop_matrix_equals_stepping_the_real_law(actuator):
    # Unsaturated and without a valve lag, the valve inversion makes the real loop linear:
    # the law stepped on the plant's own samples equals powers of the loop matrix.
    plant_p = PlantParams(actuator=actuator)
    gear = {'valve': {'spool_limit_m': 0.05}, 'spring_n_per_m': 1.0e4}
    law = _law('compensated-skyhook', {'all_gears': gear})
    laws = law.spec.build(law.params, DT)
    lin = [laws[g].linear_state_space() for g in ('nose', 'left_main', 'right_main')]
    ratio = actuator.force_per_spool_squared_n_per_m2 / lin[0].valve.gain_n_per_m2
    f = loop_matrix(plant_p, lin, DT, ratio)
    plant = AirframePlant(plant_p, DT)
    x = np.zeros(12)
    x[0], x[1], x[2] = 1e-2, 1e-3, 1e-3
    plant.reset(x)
    z = np.zeros(f.shape[0])
    z[:12] = x
    zero = np.zeros(3)
    by_hand, by_matrix = [], []
    for k in range(2000):
        s, sd = plant.strut()
        q, acc = plant.active_force(), plant.attachment_accel()
        cmd = [laws[g].update(StrutSample(step_time_ns(k, DT), s[i], sd[i], q[i], acc[i]))
               for i, g in enumerate(('nose', 'left_main', 'right_main'))]
        plant.step(np.array(cmd), zero, zero)
        z = f @ z
        by_hand.append(plant.state)
        by_matrix.append(z[:12])
    by_hand = np.array(by_hand)
    assert np.abs(np.array(cmd)).max() < 0.05  # never saturated
    np.testing.assert_allclose(np.array(by_matrix), by_hand, rtol=0,
                               atol=1e-9 * np.abs(by_hand).max())


@pytest.mark.parametrize('actuator', [ActuatorParams(),
                                      ActuatorParams(valve_time_constant_s=0.004,
                                                     transport_delay_s=0.002)])
def test_three_laws_as_one_centralised_law_are_the_same_loop(actuator):
    # A centralised linearisation that happens to be block-diagonal is the per-gear loop.
    plant_p = PlantParams(actuator=actuator)
    law = _law('compensated-skyhook', {'left_main': {'spring_n_per_m': 1.0e4}})
    laws = law.spec.build(law.params, DT)
    lin = [laws[g].linear_state_space() for g in ('nose', 'left_main', 'right_main')]
    a = np.zeros((3, 3))
    b, c, d = np.zeros((3, 9)), np.zeros((3, 3)), np.zeros((3, 9))
    for i, m in enumerate(lin):
        a[i, i], c[i, i] = m.a[0, 0], m.c[0, 0]
        b[i, 3 * i:3 * i + 3], d[i, 3 * i:3 * i + 3] = m.b[0], m.d[0]
    inputs = tuple((name, i) for i in range(3) for name in lin[0].inputs)
    central = CentralisedLinearLaw(a, b, c, d, inputs, DT, lin[0].valve)
    gain = np.array([0.9, 1.0, 0.8])
    np.testing.assert_allclose(loop_matrix(plant_p, central, DT, gain),
                               loop_matrix(plant_p, lin, DT, gain), rtol=1e-13, atol=1e-13)
    with pytest.raises(ValueError, match='do not fit'):
        CentralisedLinearLaw(a, b, c[:1], d, inputs, DT, lin[0].valve)


def test_over_cancelling_a_stronger_valve_is_unstable_and_the_default_is_not():
    # 95 % of the damping cancelled through a valve 20 % stronger than the law models is
    # negative damping (114 %); the default 80 % stays stable with a 10 ms lag as well.
    strong = PlantParams(actuator=ActuatorParams(force_gain_n_s2_per_m6=6.96e9))
    bold = law_stability(strong, _law('compensated-skyhook',
                                      {'all_gears': {'damping_fraction': 0.95}}), C, DT)
    assert not bold.stable
    assert bold.to_dict()['unstable_gain_fractions'][1] == 1.0  # unsaturated is the worst
    lagged = PlantParams(actuator=strong.actuator.replace(valve_time_constant_s=0.01))
    for plant in (P, strong, lagged):
        ok = law_stability(plant, _law('compensated-skyhook'), C, DT)
        assert ok.stable, ok.describe()
    doc = ok.to_dict()
    assert doc['stable'] and doc['margin'] > 0.0 and doc['unstable_gain_fractions'] is None
    # The slowest mode is about the velocity estimate's leak, exp(-h / tau), tau = 2 s.
    assert doc['slowest_decay_rate_per_s'] == pytest.approx(0.5, rel=1e-3)


def test_a_law_without_a_linearisation_is_not_checked():
    spec = LawSpec('mine:Opaque', NeutralLaw)
    assert law_stability(P, LawSetup(spec, spec.params()), C, DT) is None


def test_loop_stability_reports_its_worst_point():
    rep = LoopStability('x', DT, np.array([0.5, 1.0]), np.array([1.01, 0.99]))
    doc = rep.to_dict()
    assert not rep.stable and doc['spectral_radius'] == 1.01 and doc['at_gain_fraction'] == 0.5
    assert doc['unstable_gain_fractions'] == [0.5, 0.5]
    assert doc['full_gain_spectral_radius'] == 0.99
