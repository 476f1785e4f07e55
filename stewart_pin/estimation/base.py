"""What every ship-motion estimator is: one small base class.

An estimator sits between the motion sensor and the reference (see the ARCHITECTURE's data
flow): at each controller sample it is given the sensor's reading (a
:class:`~stewart_pin.simulation.faults.SensorReading`-like value: ``ship``, ``stamp``,
``fresh``, ``nan``) and returns a reading of the same kind whose ship state is its estimate of
the ship's motion *now* (predicted over the sensor's latency and the sample hold). It never
lets a non-finite sample into its state: such a reading goes on unchanged with ``nan = True``,
so that the supervisor sees it and acts, and the estimate restarts from its last good state
when the sensor recovers. Nothing in the model layer knows an estimator exists.
"""

from __future__ import annotations

import abc
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ..states import ShipSamples, ShipState

__all__ = ["EstimatedReading", "ShipMotionEstimator", "ShipSamples"]


@dataclass(frozen=True)
class EstimatedReading:
    """An estimator's output, read by the supervisor as a sensor reading.

    Attributes:
        ship: The estimated ship state at the controller's time (or the raw non-finite
            sample when ``nan``).
        stamp: The stamp of the sensor sample the estimate last used [s] (so that the
            supervisor's staleness check still sees the sensor).
        fresh: Whether the sensor delivered a message at this sample.
        nan: The sensor's sample held NaN or infinity (not used by the estimator).
    """

    ship: ShipState | None
    stamp: float
    fresh: bool = True
    nan: bool = False


class ShipMotionEstimator(abc.ABC):
    """The estimator interface (see the module docstring)."""

    name: str = ""
    block_confidence: np.ndarray | None = None
    """The confidence gains (m, 6) after each sample of the last :meth:`readings_block` (None:
    the estimator reports no :attr:`confidence`)."""

    confidence: np.ndarray | None = None
    """The gain (6,) per coordinate (x, y, z, roll, pitch, yaw) by which the estimator shrinks
    its output when it is not confident of it, 1 passing it whole (None: the estimator has no
    such gate; the run's metrics then report none). A plain attribute a plugin may set, or a
    property (:class:`~.kalman.WaveKalmanEstimator`'s)."""

    @property
    def gated(self) -> bool:
        """Whether the estimator has a confidence gate (its :attr:`confidence` is not None);
        the run's metrics then report it."""
        return self.confidence is not None

    @abc.abstractmethod
    def reading(self, t: float, reading) -> EstimatedReading:
        """The estimate at controller time ``t`` [s] from the sensor's ``reading``."""

    def readings_block(
        self, times: np.ndarray, readings: ShipSamples, fresh: np.ndarray | None = None
    ) -> ShipSamples:
        """The estimates at controller times ``times`` (m,) [s] of the sensor's readings
        ``readings`` (a flagged one has ``nan``; with sensor faults, a dropout's held reading,
        a freeze's, an older sample's, each with its stamp) and their ``fresh`` flags (m,)
        (a new message arrived; None: all), in order: what :meth:`reading` returns one at a
        time, as arrays (each output reading's ``fresh`` is its input's), the estimator's
        state after the last one the same, and :attr:`block_confidence` the
        :attr:`confidence` after each. This default calls :meth:`reading` per sample; an
        estimator may compute the block at once (the Kalman filter compiles it)."""
        out = ShipSamples(
            np.array(readings.rotations, dtype=float, order="C"),
            np.array(readings.positions, dtype=float), np.array(readings.twists, dtype=float),
            np.array(readings.accelerations, dtype=float),
            np.array(readings.stamps, dtype=float), np.array(readings.nan, dtype=bool),
        )  # fmt: skip
        gains = None
        for i, t in enumerate(np.asarray(times, dtype=float).tolist()):
            given = EstimatedReading(
                readings.state(i), float(readings.stamps[i]),
                True if fresh is None else bool(fresh[i]), bool(readings.nan[i]),
            )  # fmt: skip
            estimate = self.reading(t, given)
            if estimate.ship is not None:
                rotation, position, twist, acceleration = estimate.ship.arrays()
                out.rotations[i], out.positions[i] = rotation, position
                out.twists[i], out.accelerations[i] = twist, acceleration
            out.stamps[i], out.nan[i] = estimate.stamp, estimate.nan
            confidence = self.confidence
            if confidence is not None:
                if gains is None:
                    gains = np.ones((len(times), 6))
                gains[i] = confidence
        self.block_confidence = gains
        return out

    @abc.abstractmethod
    def reset(self) -> None:
        """Forget every sample (the state of a newly built estimator)."""

    @abc.abstractmethod
    def get_state(self) -> dict[str, np.ndarray]:
        """The estimator's state as named numpy arrays (a checkpoint carries it)."""

    @abc.abstractmethod
    def set_state(self, state: Mapping[str, np.ndarray]) -> None:
        """Restore a :meth:`get_state` value."""

    @property
    def rejected_samples(self) -> int:
        """How many non-finite samples were kept out of the state."""
        return 0
