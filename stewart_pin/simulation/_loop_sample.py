"""The law-independent parts of one controller sample of the compiled loop (numba).

A law's interval kernel (:class:`controllers.base.CompiledLaw`, e.g.
:func:`controllers._adaptive_robust_kernels.arc_interval`,
:func:`controllers._pid_kernels.pid_interval`) runs a controller sample as
:meth:`.Simulator._control` and :meth:`.Simulator._command` do, on arrays:

1. :func:`sample_inputs`: the leg sensors' measurement and, with a supervisor, its quiet
   checks of the sample, or on a planned sample (the supervisor acting: its reading, supply
   check and reference computed ahead, :mod:`._supervisor_plan`) its plant-dependent checks
   (nothing updated yet);
2. the law's own sample, its command into an array of its state;
3. :func:`sample_command`: the command faults, the supervisor's end-stop guard, then the
   supervisor's and the valves' updates (after the valve faults) and the reference the
   residual split keeps.

Either part may find that the general composition must take the sample (the supervisor would
act, the guard would cut): it returns False, and the law then gives the sample back with its
own state as it was.
"""

from __future__ import annotations

from numba import njit

from ._step import measurement_arrays, take_given
from ._supervisor_kernels import (
    SUPERVISION_PLANNED_TRACKED,
    SUPERVISION_QUIET,
    guard_commit,
    guard_cuts,
    planned_sample_check,
    quiet_commit,
    quiet_sample_check,
)
from .faults._command_kernels import command_faults
from .faults._valve_kernels import valve_faults

__all__ = ["sample_command", "sample_inputs"]


@njit(cache=True, inline="always")
def sample_inputs(loop, j, t, dt, supply):
    """The measurement of the block's sample ``j`` at time ``t`` [s] (the supply pressure
    ``supply`` [Pa]) and the supervisor's quiet checks: ``(taken, lengths [m] (6,),
    chamber pressures [Pa] (6, 2), filtered load, load baseline)``; ``taken`` False when the
    sample's reading is not valid (a sensor fault, a rejected estimate) or the supervisor
    would act on it. Without a supervisor (``supervised`` False) its checks are skipped."""
    pc, plant, m, r, sq = loop.plant_constants, loop.plant, loop.measured, loop.references, \
        loop.supervisor
    lengths, pressures, _ = measurement_arrays(pc.base, pc.top, plant.rotation,
                                               plant.translation, plant.hyd)  # fmt: skip
    if not m.valid[j]:
        return False, lengths, pressures, 0.0, 0.0
    filtered = baseline = 0.0
    if pc.supervised:
        supervision = m.supervision[j]
        if supervision == SUPERVISION_QUIET:
            quiet, filtered, baseline = quiet_sample_check(
                sq, t, m.rotation[j], m.position[j], m.twist[j], m.acceleration[j], m.stamp[j],
                pressures, lengths, r.leg_lengths[j], dt, supply,
            )  # fmt: skip
        else:  # (the reading, the supply and the reference: the plan's)
            quiet, filtered, baseline = planned_sample_check(
                sq, t, pressures, lengths, dt, supervision == SUPERVISION_PLANNED_TRACKED
            )
        if not quiet:
            return False, lengths, pressures, 0.0, 0.0
    return True, lengths, pressures, filtered, baseline


@njit(cache=True, inline="always")
def sample_command(loop, j, t, u_sat, output, lengths, filtered, baseline):
    """The law's saturated command ``u_sat`` [mA] of sample ``j`` through the command faults
    and the end-stop guard to the valves: returns False, with nothing of the supervisor, the
    plant or ``output`` changed, when the guard would report (cut a leg not guarded yet; a
    guarded leg's command is cut silently, as by the supervisor) (the law then restores its
    state and the general composition takes the sample); else the supervisor's quiet updates
    (``filtered``, ``baseline``: :func:`sample_inputs`'), ``output`` (the controller's held
    command) <- ``u_sat``, the valves' currents after the valve faults, and the sample's
    reference and ship state kept for the residual split."""
    pc, plant, m, r, sq = loop.plant_constants, loop.plant, loop.measured, loop.references, \
        loop.supervisor
    faults = loop.faults
    sent = faults.sent
    command_faults(faults.command, t, u_sat, sent)
    if pc.supervised and guard_cuts(sq, lengths, sent, t):
        return False
    quiet_commit(sq, filtered, baseline, r.leg_lengths[j], t, j,
                 m.supervision[j] == SUPERVISION_QUIET)
    guard_commit(sq, lengths, t, sent)  # (a guarded leg's command cut, silently)
    for i in range(6):
        output[i] = u_sat[i]
        plant.u_valve[i] = sent[i]
        plant.u_sent[i] = sent[i]
    valve_faults(faults.valve, t, plant.u_valve, plant.hyd, faults.spool, faults.spool_rate,
                 faults.held, faults.holding)  # fmt: skip
    take_given(loop.given, r.rotations[j], r.translations[j], r.leg_lengths[j], m.rotation[j],
               m.position[j])  # fmt: skip
    return True
