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

"""Tests of gear_control.law: the sample, the linearisation's checks and the valve model."""

import math

from gear_control.law import (ControlLaw, DEFAULT_VALVE_GAIN_N_PER_M2, LinearLaw,
                              StrutSample, ValveModel)
from gear_control.pid import PidLaw
from gear_control.skyhook import CompensatedSkyhook
from gear_hil.base.errors import ParameterError
from gear_sim import ActuatorParams
from gear_sim.actuator import ServoValve
import numpy as np
import pytest


def test_the_default_valve_model_is_the_plants_default_valve():
    plant = ActuatorParams()
    assert DEFAULT_VALVE_GAIN_N_PER_M2 == pytest.approx(
        plant.force_per_spool_squared_n_per_m2, rel=1e-4)
    model = ValveModel()
    assert model.spool_limit_m == plant.spool_limit_m
    assert model.force_sign == plant.force_sign
    assert model.max_force_n == pytest.approx(plant.max_force_n, rel=1e-4)


@pytest.mark.parametrize('sign', [-1.0, 1.0])
def test_spool_for_inverts_the_plants_valve_law(sign):
    # The plant's valve fed the law's inverse gives back the demanded force when the two
    # models agree and the spool is within travel: Q = sign K l |l| undone exactly.
    act = ActuatorParams(force_sign=sign)
    model = ValveModel(gain_n_per_m2=act.force_per_spool_squared_n_per_m2, force_sign=sign)
    demand = np.linspace(-0.99, 0.99, 41) * model.max_force_n
    valve = ServoValve(act, 1e-3, shape=demand.shape)
    np.testing.assert_allclose(valve.force(model.spool_for(demand)), demand, rtol=1e-12,
                               atol=1e-9)
    for q in (-1234.5, 0.0, 9876.0):
        assert model.spool_for(q) == pytest.approx(float(model.spool_for(np.array(q))),
                                                   rel=1e-15)
        assert isinstance(model.spool_for(q), float)


def test_clip_limits_the_travel_elementwise():
    model = ValveModel(spool_limit_m=0.002)
    assert model.clip(0.003) == 0.002 and model.clip(-0.01) == -0.002
    assert model.clip(0.001) == 0.001
    np.testing.assert_array_equal(model.clip(np.array([-1.0, 0.0, 1.0])),
                                  [-0.002, 0.0, 0.002])


def test_valve_model_is_validated():
    with pytest.raises(ParameterError, match='gain_n_per_m2'):
        ValveModel(gain_n_per_m2=0.0)
    with pytest.raises(ParameterError, match='force_sign'):
        ValveModel(force_sign=0.5)


def test_a_sample_without_imu_carries_nan():
    sample = StrutSample(5, 0.01, -0.2, 300.0)
    assert math.isnan(sample.attachment_accel_m_per_s2)


def test_built_in_laws_implement_the_protocol():
    assert isinstance(PidLaw(PidLaw.default_params('nose'), 1e-3), ControlLaw)
    assert isinstance(CompensatedSkyhook(CompensatedSkyhook.Params(), 1e-3), ControlLaw)


def test_linear_law_checks_its_shapes_and_names():
    ok = {'a': np.eye(1), 'b': np.zeros((1, 1)), 'c': np.zeros((1, 1)), 'd': np.zeros((1, 1)),
          'inputs': ('stroke_m',), 'dt_s': 1e-3, 'valve': ValveModel()}
    LinearLaw(**ok)
    LinearLaw(**{**ok, 'valve': None}, output='spool_m')
    with pytest.raises(ValueError, match='needs its valve model'):
        LinearLaw(**{**ok, 'valve': None})
    with pytest.raises(ValueError, match='do not fit'):
        LinearLaw(**{**ok, 'b': np.zeros((1, 2))})
    with pytest.raises(ValueError, match='unknown inputs'):
        LinearLaw(**{**ok, 'inputs': ('speed',)})
    with pytest.raises(ValueError, match='output'):
        LinearLaw(**ok, output='volts')
