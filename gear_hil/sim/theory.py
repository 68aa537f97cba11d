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

"""Exact stationary statistics of the passive model (Lyapunov equations).

The passive airframe is linear and the runway tracks are Ornstein-Uhlenbeck processes
(eq. 24), so the stationary covariance of every signal is exact:

* :func:`continuous_rms` solves ``F P + P F^T + G G^T = 0`` for the airframe augmented with
  the four unit shaping filters [n0, m, nL, nR] of runway_gen's independent-track layout
  (nose = n0, left = sqrt(c) m + sqrt(1-c) nL, right = sqrt(c) m + sqrt(1-c) nR). Signals
  that feed the white noise of ug_dot straight through (tyre force, unsprung acceleration)
  have infinite variance in continuous time and are returned as ``inf``.
* :func:`discrete_rms` solves ``P = Phi P Phi^T + Gamma Gamma^T`` for exactly what the
  simulator computes: the OU recursion sampled at dt, the forward-difference rate, and the
  zero-order-hold plant. Every signal is finite here, and the gap between the two is the
  discretisation error of the whole scheme.
"""

from __future__ import annotations

import math

from gear_sim import discretise, OUTPUTS, PlantParams, state_space
from gear_sim.model import N_STATE
from gear_sim.plant import output_matrix
import numpy as np
from scipy.linalg import solve_continuous_lyapunov, solve_discrete_lyapunov


def track_mixing(coherence: float) -> np.ndarray:
    """Return T (3x4): tracks = T [n0, m, nL, nR] (independent-track layout)."""
    c = float(coherence)
    a, b = math.sqrt(c), math.sqrt(1.0 - c)
    return np.array([[1.0, 0.0, 0.0, 0.0],
                     [0.0, a, b, 0.0],
                     [0.0, a, 0.0, b]])


def _rms(cov: np.ndarray) -> dict[str, float]:
    return {name: float(math.sqrt(max(v, 0.0))) for name, v in zip(OUTPUTS, np.diag(cov))}


def continuous_rms(params: PlantParams, sigma_m: float, alpha_rad_per_m: float,
                   speed_m_per_s: float, coherence: float = 0.0) -> dict[str, float]:
    """Exact stationary RMS of every passive signal in continuous time."""
    ss = state_space(params.airframe)
    y = output_matrix(params)
    t = track_mixing(coherence)
    av = alpha_rad_per_m * speed_m_per_s
    b_ug, b_rate = ss.b[:, 0:3], ss.b[:, 3:6]
    f = np.block([[ss.a, (b_ug - av * b_rate) @ t], [np.zeros((4, N_STATE)), -av * np.eye(4)]])
    g = math.sqrt(2.0 * av) * sigma_m * np.vstack([b_rate @ t, np.eye(4)])
    p = solve_continuous_lyapunov(f, -g @ g.T)
    y_x, y_ug, y_rate = y[:, :N_STATE], y[:, N_STATE:N_STATE + 3], y[:, N_STATE + 3:N_STATE + 6]
    h = np.hstack([y_x, (y_ug - av * y_rate) @ t])
    out = _rms(h @ p @ h.T)
    for name, row in zip(OUTPUTS, y_rate @ t):
        if np.any(row != 0.0):
            out[name] = math.inf
    return out


def discrete_rms(params: PlantParams, sigma_m: float, alpha_rad_per_m: float,
                 speed_m_per_s: float, dt_s: float, coherence: float = 0.0) -> dict[str, float]:
    """Exact stationary RMS of the simulator's samples (OU at dt, ZOH plant)."""
    dm = discretise(state_space(params.airframe), dt_s)
    y = output_matrix(params)
    t = track_mixing(coherence)
    phi = math.exp(-alpha_rad_per_m * speed_m_per_s * dt_s)
    s = sigma_m * math.sqrt(1.0 - phi * phi)
    bd_ug, bd_rate = dm.bd[:, 0:3], dm.bd[:, 3:6]
    big_phi = np.block([[dm.ad, (bd_ug + bd_rate * (phi - 1.0) / dt_s) @ t],
                        [np.zeros((4, N_STATE)), phi * np.eye(4)]])
    gamma = np.vstack([bd_rate @ t * s / dt_s, s * np.eye(4)])
    p = solve_discrete_lyapunov(big_phi, gamma @ gamma.T)
    y_x, y_ug, y_rate = y[:, :N_STATE], y[:, N_STATE:N_STATE + 3], y[:, N_STATE + 3:N_STATE + 6]
    h = np.hstack([y_x, (y_ug + y_rate * (phi - 1.0) / dt_s) @ t])
    d = y_rate @ t * s / dt_s
    return _rms(h @ p @ h.T + d @ d.T)
