"""The compiled (numba) form of the six-leg hydraulic equations of :mod:`.plant`.

:meth:`HydraulicPlant.derivative` and the simulator's RK4 step both call
:func:`hydraulic_derivative`; :meth:`HydraulicPlant.derivative_reference` is the independent
vectorised form the tests compare it with. The constants come packed from
:meth:`HydraulicPlant.compiled_constants` (order fixed here).
"""

from __future__ import annotations

import math

from numba import njit

__all__ = ["hydraulic_derivative"]


@njit(cache=True)
def hydraulic_derivative(c, s, xs, vs, us, res, force):
    """State derivative (into ``res``) and force (into ``force``) of six legs' hydraulics."""
    lo, hi, ps, pr, t2, k, imax = c[0], c[1], c[2], c[3], c[4], c[5], c[6]
    a1, a2, beta, cid, cec, stroke = c[7], c[8], c[9], c[10], c[11], c[12]
    v1_0, v2_0, fixed, spool_on = c[13], c[14], c[15] > 0.5, c[16] > 0.5
    w2, zw2, b, fc, inv_vs = c[17], c[18], c[19], c[20], c[21]
    lc, hi_end, kc, cc, bv1_fixed, bv2_fixed = c[22], c[23], c[24], c[25], c[26], c[27]
    n = xs.shape[0]
    for i in range(n):
        p1 = s[i]
        p2 = s[n + i]
        p1c = lo if p1 < lo else (hi if p1 > hi else p1)
        p2c = lo if p2 < lo else (hi if p2 > hi else p2)
        ui = us[i]
        ui = -imax if ui < -imax else (imax if ui > imax else ui)
        if spool_on:
            sp = s[2 * n + i]
            sd = s[3 * n + i]
            res[2 * n + i] = sd
            res[3 * n + i] = w2 * (ui - sp) - zw2 * sd
            a = -imax if sp < -imax else (imax if sp > imax else sp)
        else:
            res[2 * n + i] = 0.0
            res[3 * n + i] = 0.0
            a = ui
        d_ret1 = p1c - pr
        d_ret2 = p2c - pr
        if a >= 0.0:
            d = ps - p1c
            q1 = k * a * d / math.sqrt(math.sqrt(d * d + t2))
            q2 = -k * a * d_ret2 / math.sqrt(math.sqrt(d_ret2 * d_ret2 + t2))
        else:
            d = ps - p2c
            q1 = k * a * d_ret1 / math.sqrt(math.sqrt(d_ret1 * d_ret1 + t2))
            q2 = -k * a * d / math.sqrt(math.sqrt(d * d + t2))
        internal = cid * (p1c - p2c)
        vi = vs[i]
        xi = xs[i]
        if fixed:
            bv1, bv2 = bv1_fixed, bv2_fixed
        else:
            xc = 0.0 if xi < 0.0 else (stroke if xi > stroke else xi)
            bv1 = beta / (v1_0 + a1 * xc)
            bv2 = beta / (v2_0 - a2 * xc)
        dp1 = bv1 * (q1 - internal - cec * d_ret1 - a1 * vi)
        dp2 = bv2 * (q2 + internal - cec * d_ret2 + a2 * vi)
        if (p1 >= hi and dp1 > 0.0) or (p1 <= lo and dp1 < 0.0):
            dp1 = 0.0
        if (p2 >= hi and dp2 > 0.0) or (p2 <= lo and dp2 < 0.0):
            dp2 = 0.0
        res[i] = dp1
        res[n + i] = dp2
        f = p1c * a1 - p2c * a2 - b * vi - fc * math.tanh(vi * inv_vs)
        if xi < lc:
            pen = lc - xi
            f += kc * pen + (cc * pen * -vi if vi < 0.0 else 0.0)
        elif xi > hi_end:
            pen = xi - hi_end
            f -= kc * pen + (cc * pen * vi if vi > 0.0 else 0.0)
        force[i] = f
