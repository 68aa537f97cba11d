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

"""Tests of gear_sim.model: the matrices of model.md §1-2, entry by entry."""

from gear_sim.model import (damping_matrix, force_vector, geometry_matrix, input_matrix,
                            mass_matrix, state_space, stiffness_matrix)
from gear_sim.params import AirframeParams, GearParams
import numpy as np
import pytest

P = AirframeParams()
A, B, D, E = 7.76, 1.94, 3.8425, 3.8425


def test_mass_matrix_is_table_2():
    np.testing.assert_array_equal(np.diag(mass_matrix(P)),
                                  [22000.0, 100e3, 65e3, 130.0, 260.0, 260.0])


def _asymmetric():
    # d != e and distinct gears, so every term of the printed matrices is exercised.
    return AirframeParams(cg_to_left_main_m=3.0, cg_to_right_main_m=4.0,
                          nose=GearParams(100.0, 1.0e5, 2.0e4, 1.0e6, 1.0e3),
                          left_main=GearParams(200.0, 2.0e5, 3.0e4, 2.0e6, 2.0e3),
                          right_main=GearParams(300.0, 3.0e5, 4.0e4, 3.0e6, 3.0e3))


@pytest.mark.parametrize('kind', ['stiffness', 'damping'])
def test_matrices_match_the_printed_entries(kind):
    p = _asymmetric()
    fn, s, t = ((stiffness_matrix, 'strut_stiffness_n_per_m', 'tyre_stiffness_n_per_m')
                if kind == 'stiffness' else
                (damping_matrix, 'strut_damping_n_s_per_m', 'tyre_damping_n_s_per_m'))
    k1, k2, k3 = (getattr(g, s) for g in p.gears)
    t1, t2, t3 = (getattr(g, t) for g in p.gears)
    a, b, d, e = p.cg_to_nose_m, p.cg_to_main_m, p.cg_to_left_main_m, p.cg_to_right_main_m
    h = d - e
    expected = np.array([
        [k1 + k2 + k3, -a * k1 + b * (k2 + k3), -h * k1 - d * k2 + e * k3, -k1, -k2, -k3],
        [0, a * a * k1 + b * b * (k2 + k3), a * h * k1 - b * d * k2 + b * e * k3,
         a * k1, -b * k2, -b * k3],
        [0, 0, h * h * k1 + d * d * k2 + e * e * k3, h * k1, d * k2, -e * k3],
        [0, 0, 0, k1 + t1, 0, 0],
        [0, 0, 0, 0, k2 + t2, 0],
        [0, 0, 0, 0, 0, k3 + t3]], dtype=float)
    expected = np.triu(expected) + np.triu(expected, 1).T
    np.testing.assert_allclose(fn(p), expected, rtol=1e-14, atol=1e-9)


def test_geometry_gives_strut_deflections():
    q = np.array([0.1, 0.01, 0.02, 0.03, 0.04, 0.05])
    u, th, be, u1, u2, u3 = q
    np.testing.assert_allclose(geometry_matrix(P) @ q,
                               [u - A * th - 0.0 * be - u1, u + B * th - D * be - u2,
                                u + B * th + E * be - u3])


def test_force_vector_is_the_papers():
    p = _asymmetric()
    ug, ugd, q = np.array([1.0, 2.0, 3.0]), np.array([0.1, 0.2, 0.3]), np.array([5.0, 7.0, 11.0])
    a, b, d, e = p.cg_to_nose_m, p.cg_to_main_m, p.cg_to_left_main_m, p.cg_to_right_main_m
    h = d - e
    kt = [g.tyre_stiffness_n_per_m for g in p.gears]
    ct = [g.tyre_damping_n_s_per_m for g in p.gears]
    expected = [-(q[0] + q[1] + q[2]), -(-a * q[0] + b * q[1] + b * q[2]),
                -(-h * q[0] - d * q[1] + e * q[2])] + [
        kt[i] * ug[i] + ct[i] * ugd[i] + q[i] for i in range(3)]
    np.testing.assert_allclose(force_vector(p, ug, ugd, q), expected, rtol=1e-14)
    np.testing.assert_allclose(input_matrix(p)[:, 6:], -geometry_matrix(p).T)


def test_uniform_lift_is_a_rigid_translation():
    # A constant elevation c under every tyre: equilibrium q = c on every vertical DOF,
    # zero strut deflection.
    c = 0.01
    q = np.linalg.solve(stiffness_matrix(P), force_vector(P, [c] * 3, [0.0] * 3, [0.0] * 3))
    np.testing.assert_allclose(q, [c, 0, 0, c, c, c], atol=1e-14)


def test_positive_active_force_shortens_the_strut():
    for i in range(3):
        force = np.zeros(3)
        force[i] = 1000.0
        q = np.linalg.solve(stiffness_matrix(P), force_vector(P, [0.0] * 3, [0.0] * 3, force))
        assert (geometry_matrix(P) @ q)[i] < 0.0


def test_passive_airframe_is_stable():
    assert np.linalg.eigvals(state_space(P).a).real.max() < 0.0


def test_state_space_shape_check():
    from gear_sim.model import StateSpace
    with pytest.raises(ValueError, match='StateSpace'):
        StateSpace(np.zeros((12, 12)), np.zeros((12, 3)))
