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

"""Shaping filter of eqs. 23-24: exact discrete Ornstein-Uhlenbeck process and its spectra.

The runway elevation under one tyre at constant speed V obeys (eq. 24)::

    dz/dt = -alpha V z + w(t),    E[w(t) w(s)] = 2 alpha V sigma^2 delta(t - s)

whose stationary variance is sigma^2. Sampling it exactly at a step dt gives the AR(1)
recursion::

    z[k+1] = phi z[k] + sigma sqrt(1 - phi^2) n[k],    phi = exp(-alpha V dt)

with n[k] ~ N(0, 1) i.i.d., so Var z = sigma^2 at ANY dt (no Euler error, no dt scaling
of the noise to get right). The functions below work on the unit process (sigma = 1);
scale by sigma afterwards.

Spectral convention: ``psd_two_sided`` is eq. 23, the Fourier transform of the
autocorrelation, psi(omega) = integral R(tau) exp(-i omega tau) dtau, so that
sigma^2 = (1 / 2 pi) integral psi(omega) domega over (-inf, inf). Its one-sided density per
hertz is therefore G(f) = 2 psi(2 pi f) (integral over f in [0, inf) is sigma^2); there is
no further factor 2 pi. That is the density ``scipy.signal.welch`` estimates with its
default ``scaling='density'`` and ``return_onesided=True``.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray


def ou_coefficients(alpha_rad_per_m: float, speed_m_per_s: float,
                    dt_s: float) -> tuple[float, float]:
    """Return (phi, gain) of the exact unit-variance AR(1) step.

    Parameters
    ----------
    alpha_rad_per_m : float
        Shaping-filter wavenumber alpha, rad/m.
    speed_m_per_s : float
        Taxi speed V, m/s.
    dt_s : float
        Sample time, s.

    Returns
    -------
    phi : float
        exp(-alpha V dt), the one-step autocorrelation.
    gain : float
        sqrt(1 - phi^2), computed with expm1 so that it stays accurate at small dt.

    """
    rate = alpha_rad_per_m * speed_m_per_s * dt_s
    if not (math.isfinite(rate) and rate > 0.0):
        raise ValueError(f'alpha * V * dt must be finite and > 0, got {rate!r}')
    return math.exp(-rate), math.sqrt(-math.expm1(-2.0 * rate))


def ou_propagate(z_prev: ArrayLike, noise: ArrayLike, phi: float,
                 gain: float) -> NDArray[np.float64]:
    """Advance the unit OU process over a block of noise, along axis 0.

    Computes z[k] = phi z[k-1] + gain noise[k] for k = 0 .. n-1 starting from
    z[-1] = ``z_prev`` with ``scipy.signal.lfilter``. Calling it on consecutive blocks,
    each started from the last output of the previous one, gives bit-identical results to
    one call on the whole noise.

    Parameters
    ----------
    z_prev : array_like
        State just before the block, shape ``noise.shape[1:]``.
    noise : array_like
        Standard normal innovations, shape (n, ...), time-major.
    phi, gain : float
        Coefficients from :func:`ou_coefficients`.

    Returns
    -------
    numpy.ndarray
        z[0 .. n-1], same shape as ``noise``.

    """
    noise = np.asarray(noise, dtype=float)
    z_prev = np.asarray(z_prev, dtype=float)
    if noise.shape[0] == 0:
        return noise.copy()
    zi = (phi * np.broadcast_to(z_prev, noise.shape[1:]))[np.newaxis]
    # Imported here: scipy.signal costs about 1 s to load, and most importers of this
    # module (the CLI, the simulator's configuration) never filter.
    from scipy.signal import lfilter

    z, _ = lfilter([gain], [1.0, -phi], noise, axis=0, zi=zi)
    return z


def simulate_unit_ou(n_steps: int, phi: float, gain: float, rng: np.random.Generator,
                     size: tuple[int, ...] = ()) -> NDArray[np.float64]:
    """Draw a stationary unit-variance OU sequence of ``n_steps`` samples.

    The first sample is drawn from the stationary law N(0, 1), so the sequence is
    stationary from its first sample. Innovations are drawn as
    ``rng.standard_normal((n_steps, *size))``, sample 0 being the initial state.

    Returns
    -------
    numpy.ndarray
        Shape (n_steps, *size).

    """
    e = rng.standard_normal((n_steps, *size))
    if n_steps == 0:
        return e
    return np.concatenate([e[:1], ou_propagate(e[0], e[1:], phi, gain)], axis=0)


def psd_two_sided(omega_rad_per_s: ArrayLike, sigma_m: float, alpha_rad_per_m: float,
                  speed_m_per_s: float) -> NDArray[np.float64]:
    """Eq. 23: two-sided temporal PSD psi(omega) = 2 alpha V sigma^2 / (omega^2 + (alpha V)^2).

    Units m^2 s / rad; (1 / 2 pi) times its integral over all omega is sigma^2.
    """
    a = alpha_rad_per_m * speed_m_per_s
    omega = np.asarray(omega_rad_per_s, dtype=float)
    return 2.0 * a * sigma_m ** 2 / (omega ** 2 + a ** 2)


def psd_one_sided_per_hz(f_hz: ArrayLike, sigma_m: float, alpha_rad_per_m: float,
                         speed_m_per_s: float) -> NDArray[np.float64]:
    """One-sided PSD per hertz, G(f) = 2 psi(2 pi f), m^2/Hz; its integral over f >= 0 is sigma^2.

    This is what ``scipy.signal.welch(x, fs=1 / dt)`` estimates.
    """
    f = np.asarray(f_hz, dtype=float)
    return 2.0 * psd_two_sided(2.0 * np.pi * f, sigma_m, alpha_rad_per_m, speed_m_per_s)


def autocorrelation(tau_s: ArrayLike, sigma_m: float, alpha_rad_per_m: float,
                    speed_m_per_s: float) -> NDArray[np.float64]:
    """Autocorrelation R(tau) = sigma^2 exp(-alpha V |tau|), m^2 (inverse transform of eq. 23)."""
    tau = np.asarray(tau_s, dtype=float)
    return sigma_m ** 2 * np.exp(-alpha_rad_per_m * speed_m_per_s * np.abs(tau))
