"""The hydraulic plant a simulation integrates: six servo valves and asymmetric cylinders.

State (flat, ``4 n`` values for ``n`` legs, blocks of ``n`` in this order, see
:attr:`HydraulicPlant.P1` and friends):

* ``P1``, ``P2`` [Pa]: cap-side and rod-side chamber pressures, kept in
  ``[cavitation_pressure, relief_pressure]``;
* ``spool`` [mA]: spool position expressed as the current that would hold it there in steady state
  (so the opening is ``clip(spool, -i_N, i_N)``);
* ``spool_rate`` [mA/s]: its rate.

With ``spool_dynamics = False`` the opening is the saturated command itself and the two spool
blocks have zero derivative (they keep whatever they hold).

Equations, leg by leg (x: piston position in ``[0, stroke]``, v = dx/dt, u: command in mA):

* spool: ``s'' = w_s^2 (sat(u) - s) - 2 zeta w_s s'``, ``sat`` clipping at the rated current;
* valve (critical centre, sign-dependent paths of Eq. 7), with ``a = clip(s, -i_N, i_N)``,
  ``a+ = max(a, 0)``, ``a- = max(-a, 0)`` and ``S(dp) = dp (dp^2 + dp_t^2)^(-1/4)``, the
  square-root law regularised near zero drop (finite slope ``1/sqrt(dp_t)``, so the Jacobian is
  finite; odd, so flow reverses with the drop):

  ``Q1 = K (a+ S(p_s - P1) - a- S(P1 - p_r))``, ``Q2 = K (a- S(p_s - P2) - a+ S(P2 - p_r))``,
  with the per-land coefficient ``K = K_land`` (see :mod:`.params`);
* leakage: internal ``c_id (P1 - P2)`` from 1 to 2, external ``c_ec (P_j - p_r)`` to return;
* chambers: ``P1' = beta / V1(x) (Q1 - A1 v - c_id (P1 - P2) - c_ec (P1 - p_r))``,
  ``P2' = beta / V2(x) (Q2 + A2 v + c_id (P1 - P2) - c_ec (P2 - p_r))``;
* bounds: the pressures the equations see are clipped into ``[floor, relief]``, and a derivative
  that would push a pressure at (or beyond) a bound further out is set to zero (relief valve and
  cavitation, idealised). An integrator should call :meth:`HydraulicPlant.clip_state` after each
  step so that the stored state stays inside too;
* force on the leg, positive extending:
  ``F = P1 A1 - P2 A2 - (b v + F_c tanh(v / v_s)) + F_cushion(x, v)``, with the cushion a spring
  ``k d`` plus a one-way damper ``c (d / L_c) v_in`` at penetration ``d`` into the last ``L_c``
  of the stroke at either end (it only brakes motion towards the end).

Piston position from the leg length: ``x = leg_length - legs.length_min`` (see
:func:`piston_position`).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from ..errors import HydraulicsError, NonFiniteError, ParameterError
from ._kernel import hydraulic_derivative
from .params import HydraulicParams

__all__ = ["HydraulicPlant", "static_pressures", "piston_position", "regularised_sqrt"]


def regularised_sqrt(dp, transition: float):
    """``dp (dp^2 + dp_t^2)^(-1/4)``: ``sign(dp) sqrt(|dp|)`` with a finite slope at zero."""
    dp = np.asarray(dp, dtype=float)
    return dp / np.sqrt(np.sqrt(dp * dp + transition * transition))


def piston_position(leg_lengths, length_min: float) -> np.ndarray:
    """Piston position ``x = leg_length - length_min`` [m] (0 at the shortest leg)."""
    return np.asarray(leg_lengths, dtype=float) - length_min


_asarray = np.asarray


def _check_finite(**arrays) -> None:
    for name, value in arrays.items():
        array = np.asarray(value, dtype=float)
        if not np.all(np.isfinite(array)):
            raise NonFiniteError(
                f"hydraulic plant: {name} holds a non-finite value: {array.tolist()}"
            )


class HydraulicPlant:
    """``n_legs`` identical valve-controlled asymmetric cylinders (vectorised over the legs).

    Args:
        params: One leg's hydraulic parameters (shared by all legs).
        n_legs: Number of legs (6 for the platform).
    """

    def __init__(self, params: HydraulicParams | None = None, n_legs: int = 6) -> None:
        if params is None:
            params = HydraulicParams()
        if not isinstance(params, HydraulicParams):
            raise ParameterError(f"expected HydraulicParams, got {type(params).__name__}")
        if int(n_legs) != n_legs or n_legs < 1:
            raise ParameterError(f"must be a positive integer, got {n_legs}", "n_legs")
        n = int(n_legs)
        self.params = params
        self.n_legs = n
        self.n_state = 4 * n
        self.P1 = slice(0, n)
        self.P2 = slice(n, 2 * n)
        self.pressures = slice(0, 2 * n)
        self.spool = slice(2 * n, 3 * n)
        self.spool_rate = slice(3 * n, 4 * n)
        p = params
        # scalars cached as plain floats for the hot loop
        self._ps = p.supply_pressure
        self._pr = p.return_pressure
        self._lo = p.cavitation_pressure
        self._hi = p.relief_pressure
        self._imax = p.rated_current
        self._k = p.land_coefficient
        self._t2 = p.orifice_transition_pressure**2
        self._beta = p.bulk_modulus
        self._a1 = p.piston_area
        self._a2 = p.annulus_area
        self._cid = p.internal_leakage
        self._cec = p.external_leakage
        self._stroke = p.stroke
        self._v1_0 = p.line_volume_1
        self._v2_0 = p.line_volume_2 + p.annulus_area * p.stroke
        self._fixed_volumes = p.chamber_volumes == "fixed"
        self._spool_on = bool(p.spool_dynamics)
        self._w2 = p.spool_omega**2
        self._2zw = 2.0 * p.spool_damping * p.spool_omega
        self._b = p.viscous_friction
        self._fc = p.coulomb_friction
        self._inv_vs = 1.0 / p.friction_velocity
        self._lc = p.cushion_length
        self._kc = p.cushion_stiffness
        self._cc_per_m = p.cushion_damping / p.cushion_length
        self._hi_end = p.stroke - p.cushion_length
        v1, v2 = p.chamber_volumes_at(p.reference_position)
        self._beta_v_fixed = (p.bulk_modulus / v1, p.bulk_modulus / v2)
        self._constants = np.array(
            [
                self._lo, self._hi, self._ps, self._pr, self._t2, self._k, self._imax,
                self._a1, self._a2, self._beta, self._cid, self._cec, self._stroke,
                self._v1_0, self._v2_0, float(self._fixed_volumes), float(self._spool_on),
                self._w2, self._2zw, self._b, self._fc, self._inv_vs, self._lc,
                self._hi_end, self._kc, self._cc_per_m, self._beta_v_fixed[0],
                self._beta_v_fixed[1],
            ]
        )  # fmt: skip

    # ------------------------------------------------------------------ state helpers
    def initial_state(self, P1, P2, spool=0.0, spool_rate=0.0) -> np.ndarray:
        """A state vector from chamber pressures [Pa] and spool position [mA] (scalars or (n,))."""
        state = np.empty(self.n_state)
        state[self.P1] = P1
        state[self.P2] = P2
        state[self.spool] = spool
        state[self.spool_rate] = spool_rate
        _check_finite(state=state)
        return state

    def hold_state(self, force, position=None) -> tuple[np.ndarray, np.ndarray]:
        """The state holding ``force`` [N] at rest, and the current [mA] that holds it.

        See :func:`static_pressures`.
        """
        p1, p2, u = static_pressures(self.params, force, position, n_legs=self.n_legs)
        return self.initial_state(p1, p2, spool=u), u

    def clip_state(self, state: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """Pressures clipped into ``[cavitation_pressure, relief_pressure]`` (in place with
        ``out=state``); the spool blocks are left alone."""
        if out is None:
            out = np.array(state, dtype=float)
        elif out is not state:
            out[:] = state
        np.clip(out[self.pressures], self._lo, self._hi, out=out[self.pressures])
        return out

    def chamber_volumes(self, x) -> tuple[np.ndarray, np.ndarray]:
        """(V1, V2) [m^3] at piston positions ``x`` (clipped into the stroke)."""
        if self._fixed_volumes:
            shape = np.shape(x)
            v1, v2 = self.params.chamber_volumes_at(self.params.reference_position)
            return np.full(shape, v1), np.full(shape, v2)
        xc = np.clip(np.asarray(x, dtype=float), 0.0, self._stroke)
        return self._v1_0 + self._a1 * xc, self._v2_0 - self._a2 * xc

    # ------------------------------------------------------------------ pieces of the model
    def valve_flows(self, opening, P1, P2) -> tuple[np.ndarray, np.ndarray]:
        """Valve flows [m^3/s] into chamber 1 and into chamber 2 for a spool ``opening`` [mA].

        The opening is clipped at the rated current; pressures are used as given.
        """
        a = np.clip(np.asarray(opening, dtype=float), -self._imax, self._imax)
        P1 = np.asarray(P1, dtype=float)
        P2 = np.asarray(P2, dtype=float)
        t = math.sqrt(self._t2)
        ap, am = np.maximum(a, 0.0), np.maximum(-a, 0.0)
        q1 = self._k * (
            ap * regularised_sqrt(self._ps - P1, t) - am * regularised_sqrt(P1 - self._pr, t)
        )
        q2 = self._k * (
            am * regularised_sqrt(self._ps - P2, t) - ap * regularised_sqrt(P2 - self._pr, t)
        )
        return q1, q2

    def leakage_flows(self, P1, P2) -> tuple[np.ndarray, np.ndarray]:
        """Leakage flows [m^3/s] out of chamber 1 and out of chamber 2 (internal + external)."""
        P1 = np.asarray(P1, dtype=float)
        P2 = np.asarray(P2, dtype=float)
        internal = self._cid * (P1 - P2)
        return internal + self._cec * (P1 - self._pr), -internal + self._cec * (P2 - self._pr)

    def friction_force(self, v) -> np.ndarray:
        """Friction [N] opposing the piston velocity ``v`` [m/s] (positive for v > 0)."""
        v = np.asarray(v, dtype=float)
        return self._b * v + self._fc * np.tanh(v * self._inv_vs)

    def cushion_force(self, x, v) -> np.ndarray:
        """End-of-stroke cushion force [N] (pushes away from the nearer end)."""
        x = np.asarray(x, dtype=float)
        v = np.asarray(v, dtype=float)
        pen_lo = np.maximum(self._lc - x, 0.0)
        pen_hi = np.maximum(x - self._hi_end, 0.0)
        return self._kc * (pen_lo - pen_hi) + self._cc_per_m * (
            pen_lo * np.maximum(-v, 0.0) - pen_hi * np.maximum(v, 0.0)
        )

    def force(self, state: np.ndarray, x, v) -> np.ndarray:
        """Actuator force on the leg [N], positive extending (pressures clipped first)."""
        _check_finite(state=state, x=x, v=v)
        P = np.clip(np.asarray(state, dtype=float)[self.pressures], self._lo, self._hi)
        n = self.n_legs
        return (
            P[:n] * self._a1 - P[n:] * self._a2 - self.friction_force(v) + self.cushion_force(x, v)
        )

    # ------------------------------------------------------------------ the hot loop
    def derivative(
        self,
        state: np.ndarray,
        x: np.ndarray,
        v: np.ndarray,
        u: np.ndarray,
        out: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """State derivative and actuator force.

        Args:
            state: (4 n,) state, see the module docstring.
            x: (n,) piston positions [m] (leg length minus ``length_min``).
            v: (n,) piston velocities [m/s].
            u: (n,) valve commands [mA] (saturated at the rated current).
            out: optional (4 n,) array receiving the derivative.

        Returns:
            ``(dstate, force)``: the (4 n,) derivative and the (n,) force on each leg [N],
            positive extending.

        Raises:
            NonFiniteError: an input holds NaN or infinity.
        """
        n = self.n_legs
        state, x, v, u = _asarray(state), _asarray(x), _asarray(v), _asarray(u)
        if state.shape != (self.n_state,) or x.shape != (n,) or v.shape != (n,) or u.shape != (n,):
            raise HydraulicsError(
                f"expected a ({self.n_state},) state and ({n},) x, v, u; got "
                f"{state.shape}, {x.shape}, {v.shape}, {u.shape}"
            )
        if not math.isfinite(state.sum() + x.sum() + v.sum() + u.sum()):
            _check_finite(state=state, x=x, v=v, u=u)
            raise NonFiniteError("hydraulic plant: the inputs overflow")
        if out is None:
            out = np.empty(self.n_state)
        force = np.empty(n)
        hydraulic_derivative(
            self._constants,
            np.ascontiguousarray(state, dtype=float),
            np.ascontiguousarray(x, dtype=float),
            np.ascontiguousarray(v, dtype=float),
            np.ascontiguousarray(u, dtype=float),
            out,
            force,
        )
        return out, force

    def compiled_constants(self) -> np.ndarray:
        """The plant's constants packed for the compiled kernels (order fixed by
        :func:`~stewart_pin.hydraulics._kernel.hydraulic_derivative`); a copy."""
        return self._constants.copy()

    def derivative_reference(self, state, x, v, u) -> tuple[np.ndarray, np.ndarray]:
        """The same as :meth:`derivative`, written with the vectorised pieces (slow, readable)."""
        state = np.asarray(state, dtype=float)
        x, v, u = (np.asarray(a, dtype=float) for a in (x, v, u))
        _check_finite(state=state, x=x, v=v, u=u)
        p = self.params
        raw = state[self.pressures]
        P = np.clip(raw, self._lo, self._hi)
        P1, P2 = P[: self.n_legs], P[self.n_legs :]
        out = np.zeros(self.n_state)
        u_sat = np.clip(u, -self._imax, self._imax)
        if p.spool_dynamics:
            s, sd = state[self.spool], state[self.spool_rate]
            out[self.spool] = sd
            out[self.spool_rate] = self._w2 * (u_sat - s) - self._2zw * sd
            opening = s
        else:
            opening = u_sat
        q1, q2 = self.valve_flows(opening, P1, P2)
        l1, l2 = self.leakage_flows(P1, P2)
        v1, v2 = self.chamber_volumes(x)
        dP = np.concatenate(
            [
                self._beta / v1 * (q1 - l1 - self._a1 * v),
                self._beta / v2 * (q2 - l2 + self._a2 * v),
            ]
        )
        dP[(raw >= self._hi) & (dP > 0.0)] = 0.0
        dP[(raw <= self._lo) & (dP < 0.0)] = 0.0
        out[self.pressures] = dP
        force = P1 * self._a1 - P2 * self._a2 - self.friction_force(v) + self.cushion_force(x, v)
        return out, force


def static_pressures(
    params: HydraulicParams,
    force,
    position=None,
    n_legs: int | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Chamber pressures holding ``force`` at rest, and the valve current that holds them.

    At rest the valve must only make up the leakage. With the leak flows ``L1`` (out of chamber 1)
    and ``L2`` (out of chamber 2), the steady state is three equations in ``(P1, P2, u)``:

    * ``P1 A1 - P2 A2 = force - F_cushion(position, 0)`` (friction is zero at rest),
    * ``Q1(u, P1) = L1`` and ``Q2(u, P2) = L2`` with the plant's valve law.

    The ratio of the two valve equations eliminates ``u`` (the current is then ``L1 / (K S)``).
    The split between the chambers is set by the leakages: with internal leakage only,
    ``P1 + P2 = p_s`` (the symmetric null of a matched valve); with external leakage only,
    chamber 2 drains to ``p_r``; with both, in between. Without any leakage the pressures at rest
    are undetermined; the limit of two vanishing equal leakages is returned, with ``u = 0``.

    Args:
        params: Hydraulic parameters.
        force: Force [N] the actuator exerts (scalar or per leg), positive extending.
        position: Piston position(s) [m]; default the reference position.
        n_legs: Broadcast scalars to this many legs (default: the size of ``force``).

    Returns:
        ``(P1, P2, u_hold)`` arrays [Pa, Pa, mA].

    Raises:
        HydraulicsError: the force cannot be held between the pressure bounds.
    """
    force = np.atleast_1d(np.asarray(force, dtype=float))
    if position is None:
        position = params.reference_position
    position = np.atleast_1d(np.asarray(position, dtype=float))
    _check_finite(force=force, position=position)
    size = n_legs or max(force.size, position.size)
    force = np.broadcast_to(force, (size,))
    position = np.broadcast_to(position, (size,))
    plant = HydraulicPlant(params, n_legs=1)
    cid, cec = params.internal_leakage, params.external_leakage
    u_scale = 1.0
    if cid == 0.0 and cec == 0.0:
        cid = cec = 1e-11
        u_scale = 0.0
    out = np.empty((3, size))
    for leg in range(size):
        hyd = force[leg] - float(plant.cushion_force(position[leg], 0.0))
        out[:, leg] = _static_one(params, hyd, cid, cec)
    out[2] *= u_scale
    return out[0], out[1], out[2]


def _ratio(numerator: float, denominator: float) -> float:
    """numerator / denominator, 0 when the denominator underflows to zero (a vanishing drop)."""
    return numerator / denominator if denominator > 0.0 else 0.0


def _static_one(params: HydraulicParams, hyd_force: float, cid: float, cec: float):
    n, a1 = params.area_ratio, params.piston_area
    ps, pr = params.supply_pressure, params.return_pressure
    lo = params.cavitation_pressure
    t = params.orifice_transition_pressure
    k = params.land_coefficient
    load = hyd_force / a1  # P1 - n P2
    p2_min = max(lo, (lo - load) / n)
    p2_max = min(ps, (ps - load) / n)
    if p2_min > p2_max:
        push, pull = params.stall_force()
        raise HydraulicsError(
            f"a force of {hyd_force:.6g} N cannot be held at rest: the valve holds between "
            f"{pull:.6g} N and {push:.6g} N"
        )

    def s(dp):
        return dp / math.sqrt(math.sqrt(dp * dp + t * t))

    def leaks(p2):
        p1 = load + n * p2
        internal = cid * (p1 - p2)
        return p1, internal + cec * (p1 - pr), -internal + cec * (p2 - pr)

    def g_extend(p2):  # u >= 0: supply -> 1, 2 -> return
        p1, l1, l2 = leaks(p2)
        return l1 * s(p2 - pr) + l2 * s(ps - p1)

    def g_retract(p2):  # u <= 0: 1 -> return, supply -> 2
        p1, l1, l2 = leaks(p2)
        return l1 * s(ps - p2) + l2 * s(p1 - pr)

    grid = np.linspace(p2_min, p2_max, 401)
    for g, sign in ((g_extend, 1.0), (g_retract, -1.0)):
        values = [g(p2) for p2 in grid]
        for j in range(len(grid)):
            candidates = []
            if values[j] == 0.0:
                candidates.append(grid[j])
            elif j + 1 < len(grid) and values[j] * values[j + 1] < 0.0:
                candidates.append(brentq(g, grid[j], grid[j + 1], xtol=1e-9, rtol=1e-14))
            for p2 in candidates:
                p1, l1, l2 = leaks(p2)
                # the leak flows must run the way this valve path can feed them
                if sign > 0 and (l1 < -1e-18 or l2 > 1e-18):
                    continue
                if sign < 0 and (l1 > 1e-18 or l2 < -1e-18):
                    continue
                if sign > 0:
                    denom = s(ps - p1)
                    u = l1 / (k * denom) if denom > 0 else 0.0
                    if abs(l1) < 1e-300:
                        u = _ratio(-l2, k * s(p2 - pr))
                else:
                    denom = s(p1 - pr)
                    u = l1 / (k * denom) if denom > 0 else 0.0
                    if abs(l1) < 1e-300:
                        u = _ratio(-l2, k * s(ps - p2))
                return p1, p2, u
    raise HydraulicsError(
        f"no rest equilibrium found for a force of {hyd_force:.6g} N between the pressure bounds"
    )
