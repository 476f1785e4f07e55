"""Compiled (numba) samples of the PID family (:mod:`controllers.pid`) for the simulator's
compiled loop.

:func:`pid_sample` is :meth:`controllers.base.BaseController.step` with
:meth:`controllers.pid.PIDController._control` on arrays, operation for operation in the same
order, so the compiled loop's commands equal the Python path's bit for bit (the tests run
both):

- the input check and the leg-velocity observer
  (:func:`~controllers._filters_kernels.tracker_update_into`);
- ``x3 = P1 - n P2``, the clamped integral, ``u_fb = -(K_p e + K_I z + K_d e_dot)``;
- the velocity feedforward ``u_ff = c_ff A1 l_dot_d / (K0 f(p_L))`` (``pid-ff``), with
  :func:`flow_factor` (the twin of :meth:`~controllers.base.BaseController.flow_factor`) at
  the low-passed or the measured load pressure;
- the saturation at the rated current.

:func:`pid_interval` is the law's interval kernel (:class:`controllers.base.CompiledLaw`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

from numba import njit

from stewart_pin.packed import FloatArray1, FloatArray2, layout_rows, unpack
from stewart_pin.simulation._loop_sample import sample_command, sample_inputs
from stewart_pin.simulation._step import (
    LAW_CALL_ROW,
    interval_plant_step,
    loop_views,
    mapped_mechanism_due,
    mechanism_due,
)

from ._base_kernels import all_finite
from ._filters_kernels import tracker_update_into

__all__ = [
    "PidBlock",
    "PidConstants",
    "PidState",
    "ROW_E",
    "ROW_E_DOT",
    "ROW_LOAD_PRESSURE",
    "ROW_U",
    "ROW_U_FEEDBACK",
    "ROW_U_FEEDFORWARD",
    "ROW_U_SAT",
    "ROW_VELOCITY",
    "ROWS",
    "SAVED_SIZE",
    "flow_factor",
    "pid_interval",
]

# the rows of PidState.work: the last compiled sample's signals (controllers.pid's names)
ROW_E, ROW_E_DOT, ROW_U_FEEDBACK, ROW_U_FEEDFORWARD, ROW_LOAD_PRESSURE = 0, 1, 2, 3, 4
ROW_U, ROW_U_SAT, ROW_VELOCITY = 5, 6, 7
ROWS = 8
SAVED_SIZE = 30
"""The state a sample changes (observer position and rate, previous reference acceleration,
integral, low-passed load pressure: 5 x 6), saved at its start for a sample given back."""


class PidConstants(NamedTuple):
    """What the compiled samples of a PID controller read only (gains in mA and SI state
    units, as :class:`controllers.pid.PIDGains`)."""

    no_input: FloatArray1  # zeros: the observer's input without reference feedforward
    kp: float  # [mA/m]
    ki: float  # [mA/(m s)]
    kd: float  # [mA s/m]
    integral_limit: float  # [m s] |z| <= anti_windup_current / K_I (inf when K_I = 0)
    feedforward_gain: float  # c_ff A1 [m^2]
    flow_coefficient: float  # K0 of Eq. 7 [m^3/(s mA)]
    supply_pressure: float  # P_s [Pa]
    return_ratio: float  # P_r / P_s
    area_ratio: float  # n
    min_flow_factor: float
    pressure_gain: float  # 1 - exp(-dt / tau): the load-pressure low-pass per sample
    rated: float  # [mA]
    observer_alpha: float
    observer_beta_over_dt: float  # [1/s]
    feedforward: bool  # pid-ff
    filtered: bool  # the feedforward's p_L low-passed (else as measured)
    observer_feedforward: bool  # the observer's reference-acceleration input


class PidState(NamedTuple):
    """The controller's own arrays its compiled samples update (what
    :meth:`~controllers.pid.PIDController.get_state` reads; the simulator packs them for the
    compiled call and copies them back before the law's sync), and the law's scratch."""

    observer_position: FloatArray1  # [m]
    observer_rate: FloatArray1  # [m/s]
    previous_acceleration: FloatArray1  # the last reference's leg accelerations [m/s^2]
    output: FloatArray1  # the held (saturated) command [mA]
    integral: FloatArray1  # z [m s]
    feedforward_pressure: FloatArray1  # the low-passed load pressure [Pa] (pid-ff, filtered)
    work: FloatArray2  # (ROWS, 6) the last sample's signals
    last: FloatArray1  # (1,) NaN: no compiled sample since the last sync
    saved: FloatArray1  # (SAVED_SIZE,) a sample's starting state


class PidBlock(NamedTuple):
    """The PID computes nothing a block ahead (its law reads only the reference and the
    measurement)."""


@njit(cache=True)
def flow_factor(load_pressure, flow, supply_pressure, return_ratio, area_ratio, floor):
    """``f(p_L)`` of Eq. 7 for one leg on the branch of ``sign(flow)``, floored at ``floor``:
    :meth:`controllers.base.BaseController.flow_factor`'s arithmetic (``p = P / P_s``)."""
    pl = load_pressure / supply_pressure
    if flow >= 0.0:
        f = math.sqrt(max(1.0 - pl - area_ratio * return_ratio, 0.0))
    else:
        f = math.sqrt(max(area_ratio + pl - return_ratio, 0.0))
    return max(f, floor)


@njit(cache=True, inline="always")
def _save(st):
    k = 0
    for a in (st.observer_position, st.observer_rate, st.previous_acceleration, st.integral,
              st.feedforward_pressure):  # fmt: skip
        for i in range(6):
            st.saved[k] = a[i]
            k += 1


@njit(cache=True, inline="always")
def _restore(st):
    """The sample's starting state back (:func:`_save`), and no signals to publish: the
    general composition steps the controller on this sample, which sets them."""
    st.last[0] = math.nan
    k = 0
    for a in (st.observer_position, st.observer_rate, st.previous_acceleration, st.integral,
              st.feedforward_pressure):  # fmt: skip
        for i in range(6):
            a[i] = st.saved[k]
            k += 1


@njit(cache=True, inline="always")
def pid_sample(pc, st, lengths, pressures, l_d, ld_dot, ld_ddot, dt):
    """One sample of the PID family on arrays (the module docstring): the saturated command
    into ``st.work[ROW_U_SAT]`` and the sample's signals into ``st.work``. Returns False (the
    state as it was) when the Python path must take the sample: a non-finite input or
    command (it raises the error)."""
    if not all_finite(lengths, pressures, l_d, ld_dot, ld_ddot):
        return False
    _save(st)
    w = st.work
    tracker_update_into(
        st.observer_position, st.observer_rate, lengths, dt, st.previous_acceleration,
        ld_ddot if pc.observer_feedforward else pc.no_input, pc.observer_feedforward,
        pc.observer_alpha, pc.observer_beta_over_dt,
    )  # fmt: skip
    lim, rated = pc.integral_limit, pc.rated
    finite = True
    for i in range(6):
        st.previous_acceleration[i] = ld_ddot[i]
        velocity = st.observer_rate[i]
        x3 = pressures[i, 0] - pc.area_ratio * pressures[i, 1]
        e = lengths[i] - l_d[i]
        e_dot = velocity - ld_dot[i]
        z = min(max(st.integral[i] + dt * e, -lim), lim)
        st.integral[i] = z
        u_fb = -(pc.kp * e + pc.ki * z + pc.kd * e_dot)
        u_ff = 0.0
        if pc.feedforward:
            p_ff = x3
            if pc.filtered:
                previous = st.feedforward_pressure[i]
                p_ff = previous + pc.pressure_gain * (x3 - previous)
                st.feedforward_pressure[i] = p_ff
            f = flow_factor(p_ff, ld_dot[i], pc.supply_pressure, pc.return_ratio,
                            pc.area_ratio, pc.min_flow_factor)  # fmt: skip
            u_ff = pc.feedforward_gain * ld_dot[i] / (pc.flow_coefficient * f)
        u = u_fb + u_ff
        if not math.isfinite(u):
            finite = False
        w[ROW_E, i] = e
        w[ROW_E_DOT, i] = e_dot
        w[ROW_U_FEEDBACK, i] = u_fb
        w[ROW_U_FEEDFORWARD, i] = u_ff
        w[ROW_LOAD_PRESSURE, i] = x3
        w[ROW_U, i] = u
        w[ROW_U_SAT, i] = min(max(u, -rated), rated)
        w[ROW_VELOCITY, i] = velocity
    if not finite:
        _restore(st)
        return False
    return True


@njit(cache=True, inline="always")
def pid_loop_sample(loop, pc, st, j, t, dt, supply):
    """One controller sample of the compiled loop with this law (as
    :func:`~controllers._adaptive_robust_kernels.arc_loop_sample`). Returns False, nothing
    changed, for a sample the general composition must take."""
    taken, lengths, pressures, filtered, baseline = sample_inputs(loop, j, t, dt, supply)
    if not taken:
        return False
    r = loop.references
    if not pid_sample(pc, st, lengths, pressures, r.leg_lengths[j], r.leg_rates[j],
                      r.leg_accelerations[j], dt):
        return False  # fmt: skip
    if not sample_command(loop, j, t, st.work[ROW_U_SAT], st.output, lengths, filtered,
                          baseline):  # fmt: skip
        _restore(st)
        return False
    st.last[0] = 1.0
    return True


_PID_STATE_ROW = LAW_CALL_ROW + layout_rows(PidConstants)


@njit(cache=True)
def pid_interval(block, call, tree, j0, stop, step0, k, evaluate, supply, dt):
    """The compiled loop's steps ``j0 <= j < stop`` of a block with a PID-family controller:
    :func:`~controllers._adaptive_robust_kernels.arc_interval`'s steps with
    :func:`pid_loop_sample` as the controller sample (the same arguments and returns; the
    law's bundles :class:`PidConstants` and :class:`PidState` from the call's set, nothing
    from the block's)."""
    loop = loop_views(block, call)
    pc = unpack(PidConstants, call, LAW_CALL_ROW)
    st = unpack(PidState, call, _PID_STATE_ROW)
    constants, plant = loop.plant_constants, loop.plant
    j = j0
    while j < stop:
        if j > j0 and mechanism_due(constants, plant):
            return mapped_mechanism_due(tree, plant, loop.ship, j), j, k
        step = step0 + j
        t = loop.times[j]
        if step % constants.substeps == 0:
            if not pid_loop_sample(loop, pc, st, j, t, dt, supply):
                return 2, j, k  # LoopStatus.GENERAL_SAMPLE
        output = step % constants.output_every == 0
        supply = loop.faults.supply[j]  # (the next sample measures the supply of this step)
        code = interval_plant_step(constants, plant, loop.ship, loop.given, j, t,
                                   evaluate and j == j0, output, loop.rows, k, supply)  # fmt: skip
        if code == 4:
            return 4, j, k  # LoopStatus.SINGULAR
        if output:
            k += 1
        j += 1
        if code != 0:
            return 3, j, k  # LoopStatus.STATE_CHECK
    return 0, j, k  # LoopStatus.DONE
