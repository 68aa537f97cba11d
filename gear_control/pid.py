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

"""Discrete PID controller for one gear, or a vectorised bank of gears (pure numpy).

The control law, per gear, at sample k (period h = ``dt_s``; the plant samples the
strut deflection s(t_k) and holds the output l_k over [t_k, t_k + h))::

    e_k = r - s_k
    D_k = a D_(k-1) + c (e_k - e_(k-1)),     a = exp(-h/Tf), c = kd (1 - a) / h
    u_k = kp e_k + I_k + D_k                  (unsaturated output)
    l_k = clip(u_k, -L, L)
    I_(k+1) = I_k + ki h e_k                  (forward Euler, then anti-windup)

*Derivative.* ``D`` is the exact discretisation of the filtered derivative
kd s / (1 + Tf s) for an input that is linear between samples (the ramp-invariant, or
triangle-hold, equivalent): the backward difference (e_k - e_(k-1))/h passed through the
exactly (zero-order-hold) discretised low-pass 1/(1 + Tf s). Its pole is exactly
exp(-h/Tf), its DC gain on a ramp is exactly kd (a ramp of slope v gives kd v (1 - a^k)),
and Tf = 0 gives the plain backward difference kd (e_k - e_(k-1))/h. The derivative acts
on the error; with a constant set point that equals the derivative of -s.

*Integral.* Forward Euler (rectangle rule with e held over each sample): I_k integrates
e_0 .. e_(k-1) only, so l_k depends on e_k through the proportional and derivative paths
alone, and the anti-windup decision for step k is taken after l_k is known, without an
algebraic loop. ``I`` is stored as the integral *term* (metres of spool), ki times the
integral of e.

*Anti-windup* (see :class:`~gear_control.params.PidParams`): with
``'conditional_integration'`` the increment ki h e_k is dropped when u_k is beyond a limit
and e_k would push it further out (u_k > L and e_k > 0, or u_k < -L and e_k < 0), and the
integral term is clamped to [-L, L]. With ``'none'`` I integrates unconditionally.

*First sample.* The first :meth:`DiscretePid.update` after construction or
:meth:`DiscretePid.reset` sets e_(-1) = e_0 and D_(-1) = 0, so D_0 = 0: no derivative kick
from the initial error. I_0 = 0.

Implementation: the filter and the backward difference are carried as the single state
w_k = a D_(k-1) - c e_(k-1) (so D_k = w_k + c e_k), which makes the code exactly the
two-state realisation returned by :meth:`DiscretePid.linear_state_space`. A single
controller runs the law on Python floats (the cheapest form for one gear, as a pid node
steps it); a bank runs the same IEEE operations in the same order with one numpy call
each, so a bank element and a single controller agree bit for bit.
"""

from __future__ import annotations

import math
from typing import Callable, Sequence

from gear_control.errors import LawError, MeasurementError, ShapeMismatchError
from gear_control.law import LinearLaw
from gear_control.params import ControllerParams, PidParams
from gear_hil.base.errors import ParameterError
import numpy as np


def _coefficients(p: PidParams, dt_s: float) -> tuple[float, ...]:
    """Return (kp + c, ki h, a, c (1 - a), c, r, L, integral limit, anti-windup flag)."""
    g = p.gains
    tf = p.derivative_filter_time_constant_s
    a = math.exp(-dt_s / tf) if tf > 0.0 else 0.0
    c = g.kd_s * (1.0 - a) / dt_s
    aw = p.anti_windup == 'conditional_integration'
    limit = p.output_limit_m
    return (g.kp + c, g.ki_per_s * dt_s, a, c * (1.0 - a), c, p.reference_m, limit,
            limit if aw else math.inf, 1.0 if aw else 0.0)


class DiscretePid:
    """Discrete PID with filtered derivative, anti-windup and output clipping.

    ``DiscretePid(params, dt_s)`` is one gear: :meth:`update` takes and returns floats.
    :meth:`bank` builds several gears (trailing axis, one :class:`PidParams` each) and an
    optional leading batch shape, stepped with one numpy call per operation.

    Parameters
    ----------
    params : PidParams
        The gear's parameters.
    dt_s : float
        Sample period h (s), > 0.
    check_finite : bool, optional
        If true (default), :meth:`update` raises :class:`MeasurementError` on a NaN or
        infinite measurement and leaves the state unchanged.

    """

    def __init__(self, params: PidParams, dt_s: float, *, check_finite: bool = True):
        if not isinstance(params, PidParams):
            raise TypeError(f'params must be PidParams, got {type(params).__name__}')
        self._setup((params,), dt_s, (), check_finite)

    @classmethod
    def bank(cls, params: Sequence[PidParams] | ControllerParams, dt_s: float,
             batch: int | tuple[int, ...] | None = None, *,
             check_finite: bool = True) -> DiscretePid:
        """Build a bank of controllers, one per entry of ``params``.

        Parameters
        ----------
        params : sequence of PidParams or ControllerParams
            One entry per gear (the trailing state axis); a :class:`ControllerParams`
            gives the three gears in :data:`~gear_hil.base.gears.GEARS` order.
        dt_s : float
            Sample period h (s), > 0.
        batch : int or tuple of int, optional
            Leading batch shape (e.g. independent seeds); the state shape is
            ``(*batch, len(params))``. The gains are shared along the batch axes.
        check_finite : bool, optional
            As for the constructor.

        Returns
        -------
        DiscretePid
            A bank whose :meth:`update` takes and returns arrays of the state shape.

        """
        if isinstance(params, ControllerParams):
            params = params.per_gear()
        params = tuple(params)
        if not params or not all(isinstance(p, PidParams) for p in params):
            raise TypeError('params must be a non-empty sequence of PidParams')
        if batch is None:
            lead: tuple[int, ...] = ()
        elif isinstance(batch, (int, np.integer)):
            lead = (int(batch),)
        else:
            lead = tuple(int(b) for b in batch)
        if any(b < 1 for b in lead):
            raise ValueError(f'batch sizes must be >= 1, got {batch!r}')
        pid = cls.__new__(cls)
        pid._setup(params, dt_s, lead + (len(params),), check_finite)
        return pid

    def _setup(self, params: tuple[PidParams, ...], dt_s: float, shape: tuple[int, ...],
               check_finite: bool) -> None:
        if isinstance(dt_s, bool) or not isinstance(dt_s, (int, float)) \
                or not math.isfinite(dt_s) or not dt_s > 0.0:
            raise ParameterError('dt_s', f'must be a finite number > 0, got {dt_s!r}')
        self._params = params
        self._dt_s = float(dt_s)
        self._shape = shape
        self._check_finite = bool(check_finite)
        self._scalar = shape == ()
        self._initialised = False
        if self._scalar:
            # One controller: plain Python floats, the cheapest form for one gear (and
            # bit-identical to a bank: the same IEEE operations in the same order).
            self._coef = _coefficients(params[0], self._dt_s)
            self._kp = params[0].gains.kp
            self._i = self._w = self._u = self._l = self._e = 0.0   # as for a bank, below
            self._e_k = self._i_k = self._w_k = 0.0       # the last update's e, I, w
            self._sat = False
            return
        coef = np.array([_coefficients(p, self._dt_s) for p in params]).T  # (9, n)

        def full(row: np.ndarray) -> np.ndarray:
            # Coefficients materialised at the full state shape: same-shape ufuncs are
            # the fastest and keep a bank bit-identical to scalar controllers.
            return np.array(np.broadcast_to(row, shape), dtype=float, order='C')

        (self._kpc, self._kih, self._a, self._g, self._c, self._r, self._hi, self._ihi,
         aw) = (full(row) for row in coef)
        self._kp = full(np.array([p.gains.kp for p in params]))
        self._lo = -self._hi
        self._ilo = -self._ihi
        self._aw_all = bool(np.all(aw == 1.0))
        self._aw_any = bool(np.any(aw == 1.0))
        self._aw_mask = aw == 1.0
        z = np.zeros(shape)
        self._i = z.copy()        # integral term I_k (m)
        self._w = z.copy()        # derivative state w_k = a D_(k-1) - c e_(k-1) (m)
        self._u = z.copy()        # last unsaturated output u_k (m)
        self._l = z.copy()        # last (clipped) output l_k (m)
        self._e = z.copy()        # error e_k of the last update (retune reads it)
        self._i_k = z.copy()      # I_k and w_k the last update used (for terms())
        self._w_k = z.copy()
        self._t1 = z.copy()       # scratch
        self._t2 = z.copy()       # scratch
        self._sat = np.zeros(shape, dtype=bool)
        self._freeze = np.zeros(shape, dtype=bool)

    # ------------------------------------------------------------------ stepping

    def update(self, measurement_m: float | np.ndarray) -> float | np.ndarray:
        """Advance one sample: take the strut deflection s_k, return the output l_k.

        Parameters
        ----------
        measurement_m : float or numpy.ndarray
            Strut deflection s_k (m): a float for a single controller, an array of the
            state shape for a bank.

        Returns
        -------
        float or numpy.ndarray
            Spool displacement l_k (m), within [-L, L]; a new array for a bank.

        Raises
        ------
        ShapeMismatchError
            (a ValueError) if the measurement does not have the state shape.
        MeasurementError
            (a ValueError) if ``check_finite`` and a measurement is NaN or infinite;
            the state is then unchanged.

        """
        if self._scalar:
            return self._update_one(measurement_m)
        return self._update_bank(measurement_m)

    def _update_one(self, s: float | np.ndarray) -> float:
        """:meth:`update` of a single controller, on Python floats."""
        if type(s) is not float:
            arr = np.asarray(s, dtype=float)
            if arr.shape != ():
                raise ShapeMismatchError(f'measurement_m has shape {arr.shape}, expected ()')
            s = float(arr)
        if self._check_finite and not math.isfinite(s):
            raise MeasurementError(f'measurement_m must be finite, got {s!r}')
        kpc, kih, a, g, c, r, hi, ihi, aw = self._coef
        e = r - s
        if not self._initialised:
            # e_(-1) = e_0, D_(-1) = 0  =>  w_0 = -c e_0, D_0 = 0 (no derivative kick).
            self._w = -(c * e)
            self._initialised = True
        i, w = self._i, self._w
        # Output: u = (kp + c) e + I + w, clipped (a NaN passes through, as in a bank).
        u = kpc * e + i + w
        out = hi if u > hi else -hi if u < -hi else u
        # Derivative state: w_(k+1) = a w_k - c (1 - a) e_k.
        self._w = w * a - g * e
        self._e_k, self._i_k, self._w_k = e, i, w
        # Integral: I_(k+1) = I_k + ki h e_k, with conditional integration.
        if aw:
            # Frozen when saturated and e pushes further out; then the increment is 0.
            i = i + (0.0 if (u - out) * e > 0.0 else kih * e)
            i = ihi if i > ihi else -ihi if i < -ihi else i
        else:
            i = i + kih * e
        self._i, self._u, self._l, self._sat, self._e = i, u, out, u != out, e
        return out

    def _update_bank(self, s: float | np.ndarray) -> np.ndarray:
        """:meth:`update` of a bank, with one numpy call per operation."""
        if type(s) is not np.ndarray:
            s = np.asarray(s, dtype=float)
        if s.shape != self._shape:
            raise ShapeMismatchError(f'measurement_m has shape {s.shape}, '
                                     f'expected {self._shape}')
        # A sum is finite iff every term is (bar overflow near 1e308): one cheap call.
        if self._check_finite and not math.isfinite(np.add.reduce(s, None)):
            raise MeasurementError('measurement_m must be finite, got '
                                   f'{np.asarray(s).tolist()!r}')
        e, t1, u, w, i = self._e, self._t1, self._u, self._w, self._i
        np.subtract(self._r, s, out=e)
        if not self._initialised:
            # e_(-1) = e_0, D_(-1) = 0  =>  w_0 = -c e_0, D_0 = 0 (no derivative kick).
            np.multiply(self._c, e, out=w)
            np.negative(w, out=w)
            self._initialised = True
        # Output: u = (kp + c) e + I + w, clipped.
        np.multiply(self._kpc, e, out=u)
        u += i
        u += w
        np.maximum(u, self._lo, out=self._l)
        np.minimum(self._l, self._hi, out=self._l)
        np.not_equal(u, self._l, out=self._sat)
        np.copyto(self._i_k, i)
        np.copyto(self._w_k, w)
        # Derivative state: w_(k+1) = a w_k - c (1 - a) e_k.
        w *= self._a
        np.multiply(self._g, e, out=t1)
        w -= t1
        # Integral: I_(k+1) = I_k + ki h e_k, with conditional integration.
        np.multiply(self._kih, e, out=t1)
        if self._aw_any:
            t2 = self._t2
            np.subtract(u, self._l, out=t2)      # excess beyond the limit (0 if not sat)
            t2 *= e
            np.greater(t2, 0.0, out=self._freeze)   # saturated and e pushes further out
            if not self._aw_all:
                self._freeze &= self._aw_mask
            np.copyto(t1, 0.0, where=self._freeze)
            i += t1
            np.maximum(i, self._ilo, out=i)
            np.minimum(i, self._ihi, out=i)
        else:
            i += t1
        return self._l.copy()

    def reset(self) -> None:
        """Clear all state; the next :meth:`update` re-initialises the derivative filter."""
        self._initialised = False
        if self._scalar:
            self._i = self._w = self._u = self._l = 0.0
            self._e_k = self._i_k = self._w_k = 0.0
            self._sat = False
            return
        for arr in (self._i, self._w, self._u, self._l, self._e, self._i_k, self._w_k):
            arr.fill(0.0)
        self._sat.fill(False)

    def reset_integrator(self, where: np.ndarray | None = None) -> None:
        """Set the integral term to zero (all of it, or where ``where`` is true).

        Parameters
        ----------
        where : numpy.ndarray of bool, optional
            Mask broadcastable to the state shape, e.g. one flag per gear.

        """
        if where is None:
            mask = np.True_
        else:
            mask = np.asarray(where, dtype=bool)
            try:
                ok = np.broadcast_shapes(mask.shape, self._shape) == self._shape
            except ValueError:
                ok = False
            if not ok:
                raise ShapeMismatchError(f'where has shape {mask.shape}, not broadcastable '
                                         f'to {self._shape}')
        if self._scalar:
            if mask:
                self._i = 0.0
        else:
            np.copyto(self._i, 0.0, where=mask)

    # ------------------------------------------------------------------ live tuning

    def retune(self, params: PidParams | Sequence[PidParams]) -> Callable[[], None]:
        """Prepare new gains and limits; return the function that commits them.

        ``params`` is one :class:`PidParams` (a single controller) or one per gear (a bank).
        Only the gains and ``output_limit_m`` may differ from the running ones (the set
        point, the derivative filter and the anti-windup strategy define the state:
        :class:`~gear_control.errors.LawError` otherwise). Everything is computed here;
        the returned function only assigns, and the next :meth:`update` runs the new law
        from the present state. Bumpless (the state carries over):

        - the integral is stored as its term I (m), so a new ki changes its slope, not I;
        - the derivative term D_(k-1) is kept: its state w becomes a D_(k-1) - c' e_(k-1)
          for the new c' (the filter's pole a is unchanged), w + (c - c') e_(k-1); a new
          kd acts on the error's change only, (c' - c) (e_k - e_(k-1));
        - a new limit L' clips the next output, and with conditional integration the
          integral term is clamped to [-L', L'] (the integral never exceeds the travel).

        Not bumpless: a new kp acts on the present error at once, stepping the next
        output by (kp' - kp) e_k, as a gain change of ros2_controllers' PID does. The
        integral is not adjusted to absorb that step (it would then no longer be ki
        times the integral of e, and could exceed its clamp).
        """
        new = (params,) if isinstance(params, PidParams) else tuple(params)
        if len(new) != len(self._params) or not all(isinstance(p, PidParams) for p in new):
            raise TypeError(f'params must be {len(self._params)} PidParams')
        for old, p in zip(self._params, new):
            fixed = [name for name in ('reference_m', 'derivative_filter_time_constant_s',
                                       'anti_windup') if getattr(old, name) != getattr(p, name)]
            if fixed:
                raise LawError(f'{fixed[0]} cannot change while the PID runs')
        coef = [_coefficients(p, self._dt_s) for p in new]
        old_c = [_coefficients(p, self._dt_s)[4] for p in self._params]

        if self._scalar:
            def commit() -> None:
                if self._initialised:
                    self._w = self._w + (old_c[0] - coef[0][4]) * self._e
                limit = coef[0][7]
                self._i = limit if self._i > limit else -limit if self._i < -limit else self._i
                self._coef, self._params, self._kp = coef[0], new, new[0].gains.kp
            return commit
        rows = np.array(coef).T
        delta_c = np.broadcast_to(np.array(old_c) - rows[4], self._shape)
        kp = np.broadcast_to(np.array([p.gains.kp for p in new]), self._shape)

        def commit_bank() -> None:
            if self._initialised:
                self._w += delta_c * self._e
            for arr, row in zip((self._kpc, self._kih, self._a, self._g, self._c, self._r,
                                 self._hi, self._ihi), rows):
                np.copyto(arr, np.broadcast_to(row, self._shape))
            np.negative(self._hi, out=self._lo)
            np.negative(self._ihi, out=self._ilo)
            np.clip(self._i, self._ilo, self._ihi, out=self._i)
            np.copyto(self._kp, kp)  # terms()' P term
            self._params = new
        return commit_bank

    # ------------------------------------------------------------------ state

    def _out(self, value: float | bool | np.ndarray) -> float | bool | np.ndarray:
        # A single controller holds Python scalars; a bank's arrays are copied out.
        return value if self._scalar else value.copy()

    @property
    def integrator_m(self) -> float | np.ndarray:
        """Integral term I (m of spool, ki times the integral of e) used at the next step."""
        return self._out(self._i)

    @property
    def output_m(self) -> float | np.ndarray:
        """Last output l_k (m), after clipping; 0 before the first update."""
        return self._out(self._l)

    @property
    def unsaturated_output_m(self) -> float | np.ndarray:
        """Last output before clipping, u_k (m)."""
        return self._out(self._u)

    @property
    def reference_m(self) -> float | np.ndarray:
        """Set point r (m)."""
        return self._coef[5] if self._scalar else self._r.copy()

    @property
    def error_m(self) -> float | np.ndarray:
        """Error e_k = r - s_k of the last update (m); 0 before the first."""
        return self._out(self._e_k if self._scalar else self._e)

    @property
    def p_term_m(self) -> float | np.ndarray:
        """Proportional term kp e_k of the last update (m of spool)."""
        return self._kp * self._out(self._e_k if self._scalar else self._e)

    @property
    def i_term_m(self) -> float | np.ndarray:
        """Integral term I_k the last update used (m of spool)."""
        return self._out(self._i_k)

    @property
    def d_term_m(self) -> float | np.ndarray:
        """Derivative term D_k = w_k + c e_k of the last update (m of spool).

        p_term_m + i_term_m + d_term_m is the unsaturated output u_k up to rounding (u_k is
        computed as (kp + c) e_k + I_k + w_k).
        """
        if self._scalar:
            return self._w_k + self._coef[4] * self._e_k
        return self._w_k + self._c * self._e

    @property
    def saturated(self) -> bool | np.ndarray:
        """Whether the last output was clipped (|u_k| > L), per element."""
        return self._out(self._sat)

    @property
    def shape(self) -> tuple[int, ...]:
        """State shape: () for one controller, ``(*batch, n_gears)`` for a bank."""
        return self._shape

    @property
    def dt_s(self) -> float:
        """Sample period h (s)."""
        return self._dt_s

    @property
    def params(self) -> tuple[PidParams, ...]:
        """Parameters, one per gear (a 1-tuple for a single controller)."""
        return self._params

    # ------------------------------------------------------------------ analysis

    def linear_state_space(self, gear: int | None = None
                           ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Return the discrete (A, B, C, D) of one unsaturated controller, e_k to l_k.

        The state is x_k = [I_k, w_k] (integral term, derivative state, both m)::

            x_(k+1) = A x_k + B e_k,   l_k = C x_k + D e_k

            A = [[1, 0], [0, a]],  B = [[ki h], [-c (1 - a)]],  C = [[1, 1]],
            D = [[kp + c]]

        i.e. l(z)/e(z) = kp + ki h / (z - 1) + c (z - 1) / (z - a). After the first
        update from rest, x_0 = [0, -c e_0]. Sample period: :attr:`dt_s`.

        Parameters
        ----------
        gear : int, optional
            Index along the trailing axis; required for a bank, omitted for a single
            controller.

        Returns
        -------
        tuple of numpy.ndarray
            A (2, 2), B (2, 1), C (1, 2), D (1, 1).

        """
        if self._shape == ():
            if gear not in (None, 0):
                raise IndexError(f'a single controller has no gear {gear}')
            p = self._params[0]
        else:
            if gear is None:
                raise ValueError('gear index required for a bank')
            p = self._params[gear]
        kpc, kih, a, g, *_ = _coefficients(p, self._dt_s)
        return (np.array([[1.0, 0.0], [0.0, a]]), np.array([[kih], [-g]]),
                np.array([[1.0, 1.0]]), np.array([[kpc]]))

    def __repr__(self) -> str:
        """Return a short description."""
        return f'DiscretePid(shape={self._shape}, dt_s={self._dt_s:g})'


class PidLaw:
    """The paper's PID as a control law: :class:`DiscretePid` on the stroke, bit for bit.

    It uses the sample's stroke only (``e = r - s``); the commands equal a bare
    :class:`DiscretePid` stepped on the same strokes.
    """

    Params = PidParams
    GearParams = ControllerParams
    needs_imu = False
    #: What may change while the law runs (gear_control.live): the gains and the limit.
    LIVE = ('gains.kp', 'gains.ki_per_s', 'gains.kd_s', 'output_limit_m')

    def __init__(self, params: PidParams, dt_s: float):
        self.pid = DiscretePid(params, dt_s)

    @classmethod
    def default_params(cls, gear: str) -> PidParams:
        """Return the paper's PID of ``gear`` (:class:`ControllerParams` defaults)."""
        return getattr(ControllerParams(), gear)

    @classmethod
    def bank(cls, params: Sequence[PidParams], dt_s: float,
             batch: int | None = None) -> PidLaw:
        """Return one law on arrays, as :meth:`DiscretePid.bank` builds: a gear per entry."""
        law = cls.__new__(cls)
        law.pid = DiscretePid.bank(params, dt_s, batch=batch)
        return law

    @property
    def shape(self) -> tuple[int, ...]:
        """``()`` for one gear's law, ``(..., 3)`` for a bank."""
        return self.pid.shape

    def reset(self) -> None:
        """Clear the PID's state."""
        self.pid.reset()

    def update(self, sample) -> float | np.ndarray:
        """Return l_k for the sample's stroke s_k."""
        return self.pid.update(sample.stroke_m)

    def retune(self, params) -> Callable[[], None]:
        """Prepare new gains or limit (one PidParams, or one per gear for a bank).

        Returns the commit (:meth:`DiscretePid.retune`: I, D and the limit bumpless, a kp
        change acting on the present error at once; LawError if refused).
        """
        return self.pid.retune(params)

    def terms(self) -> dict[str, float | np.ndarray]:
        """Return the last update's terms, :data:`PID_TERMS` (spool metres, SI units).

        The set point and error, the P, I and D terms (their sum is the unsaturated output
        up to rounding), the unsaturated and the clipped output, whether it was clipped, and
        the integral term the next update will use (after anti-windup).
        """
        pid = self.pid
        return {'reference_m': pid.reference_m, 'error_m': pid.error_m,
                'p_term_m': pid.p_term_m, 'i_term_m': pid.i_term_m, 'd_term_m': pid.d_term_m,
                'unsaturated_m': pid.unsaturated_output_m, 'output_m': pid.output_m,
                'saturated': pid.saturated, 'integral_m': pid.integrator_m}

    def linear_state_space(self, gear: int | None = None):
        """Return the PID's linearisation from the stroke to the spool (e = r - s)."""
        a, b, c, d = self.pid.linear_state_space(gear)
        return LinearLaw(a, -b, c, -d, ('stroke_m',), self.pid.dt_s, output='spool_m')


#: The names of :meth:`PidLaw.terms`, in order.
PID_TERMS = ('reference_m', 'error_m', 'p_term_m', 'i_term_m', 'd_term_m', 'unsaturated_m',
             'output_m', 'saturated', 'integral_m')
