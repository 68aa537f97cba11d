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

"""Equations of motion of the 6-DOF taxiing airframe (model.md §1-2), as matrices.

Generalised coordinates ``q = [u, theta, beta, u1, u2, u3]`` (bounce, pitch, roll and the
three unsprung masses), small deviations from static equilibrium, SI units.
The state is ``x = [q, qdot]`` (12) and the input ``w = [ug, ug_dot, Q]`` (9): runway
elevation and its rate under the nose, left-main and right-main tyres, and the three active
strut forces. ``M qddot + C qdot + K q = F(ug, ug_dot, Q)``.
"""

from __future__ import annotations

from dataclasses import dataclass

from gear_sim.params import AirframeParams
import numpy as np

DOF = ('bounce', 'pitch', 'roll', 'nose_unsprung', 'left_main_unsprung', 'right_main_unsprung')
STATES = tuple(f'{d}_position' for d in DOF) + tuple(f'{d}_velocity' for d in DOF)
INPUTS = ('nose_elevation', 'left_main_elevation', 'right_main_elevation',
          'nose_elevation_rate', 'left_main_elevation_rate', 'right_main_elevation_rate',
          'nose_active_force', 'left_main_active_force', 'right_main_active_force')
N_DOF, N_STATE, N_INPUT = 6, 12, 9


def geometry_matrix(p: AirframeParams) -> np.ndarray:
    """Return G (3x6), the strut deflections s = [p, q, r] = G q."""
    a, b, d, e, h = (p.cg_to_nose_m, p.cg_to_main_m, p.cg_to_left_main_m,
                     p.cg_to_right_main_m, p.nose_lateral_offset_m)
    return np.array([[1.0, -a, -h, -1.0, 0.0, 0.0],
                     [1.0, b, -d, 0.0, -1.0, 0.0],
                     [1.0, b, e, 0.0, 0.0, -1.0]])


def _per_gear(p: AirframeParams, name: str) -> np.ndarray:
    return np.array([getattr(g, name) for g in p.gears])


def mass_matrix(p: AirframeParams) -> np.ndarray:
    """Return M = diag(M, Iyy, Ixx, m1, m2, m3)."""
    return np.diag([p.fuselage_mass_kg, p.pitch_inertia_kg_m2, p.roll_inertia_kg_m2,
                    *_per_gear(p, 'unsprung_mass_kg')])


def _strut_plus_tyre(p: AirframeParams, strut: str, tyre: str) -> np.ndarray:
    g = geometry_matrix(p)
    out = g.T @ np.diag(_per_gear(p, strut)) @ g
    out[3:, 3:] += np.diag(_per_gear(p, tyre))
    return out


def stiffness_matrix(p: AirframeParams) -> np.ndarray:
    """Return K = G^T diag(ks) G + diag(0, 0, 0, kt)."""
    return _strut_plus_tyre(p, 'strut_stiffness_n_per_m', 'tyre_stiffness_n_per_m')


def damping_matrix(p: AirframeParams) -> np.ndarray:
    """Return C = G^T diag(cs) G + diag(0, 0, 0, ct)."""
    return _strut_plus_tyre(p, 'strut_damping_n_s_per_m', 'tyre_damping_n_s_per_m')


def input_matrix(p: AirframeParams) -> np.ndarray:
    """Return E (6x9) with F = E w, w = [ug, ug_dot, Q].

    The active-force block is -G^T: the fuselage rows are -G[:, :3]^T Q and the unsprung
    rows +Q, so a positive Q acts as extra strut tension (model.md §2).
    """
    e = np.zeros((N_DOF, N_INPUT))
    e[3:, 0:3] = np.diag(_per_gear(p, 'tyre_stiffness_n_per_m'))
    e[3:, 3:6] = np.diag(_per_gear(p, 'tyre_damping_n_s_per_m'))
    e[:, 6:9] = -geometry_matrix(p).T
    return e


def force_vector(p: AirframeParams, elevation_m, elevation_rate_m_per_s,
                 active_force_n) -> np.ndarray:
    """Return F (..., 6) for inputs of shape (..., 3)."""
    w = np.concatenate([np.asarray(elevation_m, float), np.asarray(elevation_rate_m_per_s, float),
                        np.asarray(active_force_n, float)], axis=-1)
    return w @ input_matrix(p).T


@dataclass(frozen=True)
class StateSpace:
    """Continuous-time model xdot = A x + B w with named states and inputs."""

    a: np.ndarray
    b: np.ndarray
    states: tuple[str, ...] = STATES
    inputs: tuple[str, ...] = INPUTS

    def __post_init__(self) -> None:
        n = len(self.states)
        if self.a.shape != (n, n) or self.b.shape != (n, len(self.inputs)):
            raise ValueError(f'StateSpace: A must be {n}x{n} and B {n}x{len(self.inputs)}, '
                             f'got {self.a.shape} and {self.b.shape}')


def state_space(p: AirframeParams) -> StateSpace:
    """Return the continuous-time airframe model."""
    minv = np.linalg.inv(mass_matrix(p))
    a = np.zeros((N_STATE, N_STATE))
    a[:N_DOF, N_DOF:] = np.eye(N_DOF)
    a[N_DOF:, :N_DOF] = -minv @ stiffness_matrix(p)
    a[N_DOF:, N_DOF:] = -minv @ damping_matrix(p)
    b = np.zeros((N_STATE, N_INPUT))
    b[N_DOF:, :] = minv @ input_matrix(p)
    return StateSpace(a, b)
