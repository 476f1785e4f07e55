"""The supervisor's plan: its acting samples a block ahead, for the compiled loop.

When the supervisor acts (reduced, hold, park, a blend, the sensor unhealthy) the reference
it gives the controller depends on the plant only through a few checks: the chamber pressures
at a bound, the load filter, the tracking error, the end-stop guard. Everything else it does
(:meth:`.Supervisor.reading` of the readings, which are computed ahead; the supply check, the
supply being exogenous; the composition of the reference from the compensating one: the
reduced mode's ``alpha``, the hold and park poses, the blends) depends on exogenous inputs and
on its own state. So a plan runs those parts ahead on a copy of the supervisor
(:meth:`.Supervisor.plan_copy`, :meth:`.Supervisor.planned_sample`) over a run of the block's
controller samples, and keeps per sample the ship state and the reference the controller will
get (arrays of the compiled loop: :class:`~._step.MeasuredShip`, :class:`~._step.ReferenceArrays`,
on which the law's terms ahead are computed), whether the tracking check runs, the mode, and
the copy's state after it (:meth:`.Supervisor.plan_snapshot`).

The compiled samples then make the plant-dependent checks
(:func:`~._supervisor_kernels.planned_sample_check`, the guard); a sample on which one of them
would act is given back to the general composition, and the real supervisor takes the state
after the last sample taken (:meth:`SupervisorPlan.take`: the snapshot, and the compiled
samples' load filter and guard memory). A plan ends before a sample on which the supervisor
reports (an event: a mode change, a sensor fault, the supply lost...; that sample is not valid
in the plan's arrays, so the general composition takes it and reports), before a sample it
cannot plan (a sensor fault's reading of a perfect sensor: the injector reads it itself), after
a sample from which the supervisor may be quiet again and the next reading is one the quiet
checks take (the compiled call stops there, and they take over), or after ``limit`` samples
(a plan cut short by the plant is planned again from there: the plans grow while none is cut,
so that a run of samples given back one after another costs a short plan each, not the
block's rest).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np

from ._step import MeasuredShip, ReferenceArrays
from ._supervisor_kernels import (
    Q_LAST_SAMPLE,
    Q_TAKEN,
    SUPERVISION_PLANNED,
    SUPERVISION_PLANNED_TRACKED,
    SupervisorQuiet,
)

__all__ = ["SupervisorPlan", "plan_samples"]


class SupervisorPlan(NamedTuple):
    """A plan of the supervisor's samples (:func:`plan_samples`)."""

    measured: MeasuredShip  # the ship states the controller gets (valid: the planned samples)
    references: ReferenceArrays  # the references it gets
    samples: np.ndarray  # (m,) the planned controller samples (steps of the block)
    snapshots: dict[int, dict[str, Any]]  # the supervisor's state after each, by step
    modes: np.ndarray  # (n,) float: the mode at each step of the block (the rows' series)
    until: int  # the step the compiled call stops at, the set rebuilt (the block's end: none)

    def take(self, supervisor, bundle: SupervisorQuiet) -> None:
        """The real ``supervisor`` in the state after the last planned sample the compiled
        loop took (none: as it was), with what the compiled samples changed in ``bundle``
        (:meth:`.Supervisor.take_planned`)."""
        s = bundle.scalars
        snapshot = self.snapshots[int(s[Q_LAST_SAMPLE])] if s[Q_TAKEN] > 0.0 else None
        supervisor.take_planned(bundle, snapshot)


def plan_samples(
    supervisor,
    samples: np.ndarray,
    times: np.ndarray,
    sample_input: Callable[[int], Any],
    supply_at: Callable[[int], float],
    dt: float,
    measured: MeasuredShip,
    references: Any,
    limit: int,
) -> SupervisorPlan | None:
    """The plan of the block's controller ``samples`` (step indices, in order) from the
    ``supervisor``'s present state (left unchanged), at most ``limit`` of them; None when its
    first sample cannot be planned.

    Args:
        supervisor: The :class:`.Supervisor` (its state read, not changed).
        samples: The block's controller samples left (step indices, in order).
        times: The block's step times [s].
        sample_input: ``sample_input(j) -> (reading, reference_of)`` for the sample at step
            ``j``: the reading the supervisor checks and ``reference_of(ship, needed)``, the
            loop's reference of the ship state it passes on (the compensating one); or None:
            the sample cannot be planned (the general composition takes it).
        supply_at: The measured supply pressure [Pa] of the sample at a step.
        dt: The controller period [s].
        measured: The block's measured ship states (:class:`~._step.MeasuredShip`; the plan's
            arrays start as copies, the planned rows overwritten).
        references: Their references (the arrays of :class:`~._step.ReferenceArrays`).
        limit: The most samples the plan takes.
    """
    copy = supervisor.plan_copy()
    n = len(times)
    rotation, position = measured.rotation.copy(), measured.position.copy()
    twist, acceleration = measured.twist.copy(), measured.acceleration.copy()
    valid = np.zeros(n, dtype=bool)
    supervision = np.zeros(n, dtype=np.int64)
    out = ReferenceArrays(*(np.array(getattr(references, name))
                            for name in ReferenceArrays._fields))  # fmt: skip
    snapshots: dict[int, dict[str, Any]] = {}
    planned: list[int] = []
    mode_after: list[float] = []
    until = n
    samples = samples.tolist()
    for i, j in enumerate(samples):
        if len(planned) >= limit:
            until = j
            break
        given = sample_input(j)
        if given is None:
            break
        reading, reference_of = given
        ship, reference, tracked = copy.planned_sample(float(times[j]), reading, reference_of,
                                                       dt, supply_at(j))  # fmt: skip
        if copy.events:  # (the supervisor reports: the general composition takes the sample)
            break
        rotation[j], position[j], twist[j], acceleration[j] = ship.arrays()
        (out.rotations[j], out.translations[j], out.twists[j],
         out.accelerations[j]) = reference.platform.arrays()  # fmt: skip
        out.leg_lengths[j] = reference.leg_lengths
        out.leg_rates[j] = reference.leg_rates
        out.leg_accelerations[j] = reference.leg_accelerations
        valid[j] = True
        supervision[j] = SUPERVISION_PLANNED_TRACKED if tracked else SUPERVISION_PLANNED
        snapshots[j] = copy.plan_snapshot()
        planned.append(j)
        mode_after.append(float(copy.mode))
        following = samples[i + 1] if i + 1 < len(samples) else n
        if copy.may_be_quiet() and (following == n or measured.valid[following]):
            until = following  # (the quiet checks from the next sample on)
            break
    if not planned:
        return None
    # (each planned sample's mode up to the next one's step; the supervisor's before the first)
    last = np.searchsorted(np.array(planned), np.arange(n), side="right") - 1
    modes = np.where(last >= 0, np.array(mode_after)[np.maximum(last, 0)], float(supervisor.mode))
    return SupervisorPlan(
        MeasuredShip(rotation, position, twist, acceleration, measured.stamp, valid,
                     supervision),  # fmt: skip
        out, np.array(planned, dtype=np.int64), snapshots, modes, until,
    )  # fmt: skip
