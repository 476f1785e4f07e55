"""Plausibility limits of a run: values the hard limits allow but no one means, refused unless
the run spec says ``force = true`` (``stewart-pin simulate --force``).

========================= ======================================= ===========================
check                     refused when                            why
========================= ======================================= ===========================
step                      ``step < MIN_STEP`` (1e-5 s)            the plant needs no finer
                                                                  step (1e-3 s converges); a
                                                                  typo like 1e-9 s means
                                                                  3e9 steps, hours of wall time
duration                  ``duration > MAX_DURATION`` (one day)   a sea state is hours; a
                                                                  day of simulated time is
                                                                  days of wall time
sea beyond the stroke     the ship motion at the platform needs   the supervisor would only
                          more than ``MAX_SEA_RATIO`` (10) times  park the platform: nothing
                          the legs' stroke                        to learn, a typo (hs = 50 m)
========================= ======================================= ===========================

The sea check samples the ship-motion source over the run or its first 300 s
(:data:`SEA_WINDOW`), whichever is longer (over the run only when the source cannot be sampled
that far, e.g. a short recording; at most 20 000 instants, every 0.25 s up to 5000 s, sparser
beyond: an estimate good to the 10x it tests),
computes the reference leg lengths that would hold the platform still in the world
(:class:`~stewart_pin.reference.ReferenceGenerator`, no supervisor) and compares each leg's
largest excursion from its neutral length with the stroke available on that side.

The hard limits (``step <= 0.01 s``, ``duration / step <= 1e10``, ...) stay in force with
``force = true``.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ImplausibleInputError, StewartPinError

__all__ = [
    "MAX_SEA_RATIO",
    "check_step_and_duration",
    "sea_stroke_ratio",
    "check_sea",
]

MIN_STEP = 1e-5
"""Smallest plausible integration step [s]."""
MAX_DURATION = 86400.0
"""Longest plausible simulated time [s] (one day)."""
MAX_SEA_RATIO = 10.0
"""Largest plausible ratio of the leg excursion a sea asks for to the stroke available."""
SEA_WINDOW = 300.0
"""Shortest span [s] of the ship motion the sea check samples (a short run of a wild sea is
still a wild sea): dozens of wave periods."""
SEA_SPACING = 0.25
"""Sampling interval [s] of the sea check (12 samples in a 3 s wave: the peak is missed by at
most 1 - cos(pi / 12) = 3.4 %), widened beyond 20 000 samples."""

_INSIST = "set force = true in the run spec (or pass --force to stewart-pin simulate) to insist"


def check_step_and_duration(step: float, duration: float, force: bool) -> None:
    """Refuse a step below :data:`MIN_STEP` or a duration beyond :data:`MAX_DURATION`.

    Raises:
        ImplausibleInputError: naming the field, the value, its cost and how to insist.
    """
    if force:
        return
    if step < MIN_STEP:
        steps = duration / step
        raise ImplausibleInputError(
            f"{step:g} s is below the smallest plausible step {MIN_STEP:g} s "
            f"({steps:.3g} integration steps for {duration:g} s simulated); {_INSIST}",
            "step",
        )
    if duration > MAX_DURATION:
        raise ImplausibleInputError(
            f"{duration:g} s ({duration / 3600.0:.3g} h) of simulated time is more than the "
            f"plausible {MAX_DURATION:g} s (one day); {_INSIST}",
            "duration",
        )


def sea_stroke_ratio(motion, reference, legs, duration: float) -> tuple[float, str]:
    """How many times the legs' stroke the ship motion asks for, and which leg and end.

    Args:
        motion: The ship-motion source (:class:`~stewart_pin.ship.ShipMotion`).
        reference: The run's :class:`~stewart_pin.reference.ReferenceGenerator`.
        legs: The platform's :class:`~stewart_pin.params.LegParams` (``length_min``,
            ``length_max``) [m].
        duration: The run's simulated time [s].

    Returns:
        (ratio, where): the largest over the legs and the sampled instants of the excursion
        from the neutral length divided by the stroke from neutral to that end; NaN when the
        source cannot be sampled (the run itself will then say why).
    """
    lengths = None
    for span in (max(duration, SEA_WINDOW), duration):
        n = int(min(20_000, max(2, math.ceil(span / SEA_SPACING) + 1)))
        try:
            ship = motion.sample(np.linspace(0.0, span, n))
            block = reference.block(ship.rotation, ship.position, ship.twist, ship.acceleration)
        except StewartPinError:  # e.g. a recorded motion shorter than the window
            continue
        lengths = block.leg_lengths
        break
    if lengths is None or not np.all(np.isfinite(lengths)):
        return math.nan, ""
    still = (np.eye(3)[None], np.zeros((1, 3)), np.zeros((1, 6)), np.zeros((1, 6)))
    neutral = reference.block(*still).leg_lengths[0]
    longer = (lengths - neutral).max(axis=0) / (legs.length_max - neutral)
    shorter = (neutral - lengths).max(axis=0) / (neutral - legs.length_min)
    if longer.max() >= shorter.max():
        leg = int(np.argmax(longer))
        return float(longer[leg]), f"leg {leg + 1} towards its longest length"
    leg = int(np.argmax(shorter))
    return float(shorter[leg]), f"leg {leg + 1} towards its shortest length"


def check_sea(spec, motion, reference) -> float:
    """Refuse a sea asking more than :data:`MAX_SEA_RATIO` times the stroke (unless
    ``spec.force``); returns the ratio (NaN when not estimated).

    Raises:
        ImplausibleInputError: naming ``ship_motion``, the ratio and how to insist.
    """
    if spec.force:
        return math.nan
    ratio, where = sea_stroke_ratio(motion, reference, spec.platform.legs, spec.duration)
    if ratio > MAX_SEA_RATIO:
        raise ImplausibleInputError(
            f"the ship motion asks {ratio:.3g} times the stroke ({where}, the platform held "
            f"still in the world), more than the plausible {MAX_SEA_RATIO:g} times; {_INSIST}",
            "ship_motion",
        )
    return ratio
