"""The library's exceptions: one base class, one child per kind of failure.

Every error says what was wrong and what is allowed, so that a user (or the command line, which
turns any :class:`StewartPinError` into exit code 2 and a one-line message) never has to read a
traceback to understand a bad input.
"""

from __future__ import annotations

__all__ = [
    "StewartPinError",
    "ParameterError",
    "UnitError",
    "ImplausibleInputError",
    "ConfigFileError",
    "KinematicsError",
    "UnreachablePoseError",
    "StrokeLimitError",
    "SingularityError",
    "ForwardKinematicsError",
    "NonFiniteError",
    "DynamicsError",
    "HydraulicsError",
    "ShipMotionError",
    "ShipSpecError",
    "RecordedMotionError",
    "SensorSpecError",
    "EstimatorError",
    "EstimatorSpecError",
    "ControllerError",
    "SimulationError",
    "SimulationDivergedError",
    "ResultsError",
    "OptionalDependencyError",
    "PluginError",
    "LinearisationError",
    "OperatingPointError",
    "CampaignError",
]


class StewartPinError(Exception):
    """Base class of every error raised on purpose by stewart-pin."""


class ParameterError(StewartPinError, ValueError):
    """A parameter is missing, unknown, of the wrong type or non-physical.

    Attributes:
        field: Dotted path of the offending field (``"payload.mass"``), or ``""``.
    """

    def __init__(self, message: str, field: str = "") -> None:
        self.field = field
        super().__init__(f"{field}: {message}" if field else message)


class UnitError(ParameterError):
    """A quantity was given in a unit of the wrong dimension or an unknown unit."""


class ImplausibleInputError(ParameterError):
    """A value inside the hard limits but far outside any plausible use (a step below 10 us,
    a run longer than a day, a sea ten times beyond the stroke): refused unless the run spec
    says ``force = true`` (``--force`` on the command line)."""


class ConfigFileError(StewartPinError):
    """A file could not be read or parsed (TOML syntax, CSV layout, missing file)."""


class KinematicsError(StewartPinError):
    """Base class of kinematic failures."""


class UnreachablePoseError(KinematicsError):
    """A platform pose cannot be assembled (a leg would leave its stroke, or no assembly)."""


class StrokeLimitError(UnreachablePoseError):
    """A leg length lies outside ``[stroke_min, stroke_max]``.

    Attributes:
        leg_lengths: The six leg lengths that were asked for [m].
        legs: Zero-based indices of the legs out of their stroke.
    """

    def __init__(self, message: str, leg_lengths=None, legs=()) -> None:
        self.leg_lengths = leg_lengths
        self.legs = tuple(legs)
        super().__init__(message)


class SingularityError(KinematicsError):
    """The leg Jacobian is singular or too badly conditioned at this pose."""


class ForwardKinematicsError(KinematicsError):
    """Newton's method for the forward kinematics did not converge."""


class NonFiniteError(StewartPinError, ValueError):
    """An input or a state holds NaN or infinity."""


class DynamicsError(StewartPinError):
    """A dynamics computation failed (singular constraint system, bad state)."""


class HydraulicsError(StewartPinError):
    """A hydraulic model was given an invalid state or command."""


class ShipMotionError(StewartPinError):
    """A ship-motion source or spec is invalid."""


class ShipSpecError(ShipMotionError, ParameterError):
    """A ship-motion or sensor spec table is invalid; ``field`` is the dotted path of the key."""


class RecordedMotionError(ShipMotionError, ConfigFileError):
    """A recorded motion file is malformed (columns, units, time axis, values)."""


class SensorSpecError(ParameterError, ShipMotionError):
    """A motion-sensor spec is invalid (a field out of range, an unknown preset or key)."""


class EstimatorError(StewartPinError):
    """A ship-motion estimator broke its interface in a run (a plugin's block gave the wrong
    shapes or left out what the simulator needs)."""


class EstimatorSpecError(ParameterError):
    """A ship-motion estimator spec is invalid (an unknown name, a tuning that is not
    positive definite)."""


class ControllerError(StewartPinError):
    """A controller was given invalid gains, a bad spec or a non-finite measurement."""


class SimulationError(StewartPinError):
    """A simulation could not be set up or run."""


class SimulationDivergedError(SimulationError):
    """The simulated state left its physical bounds or became non-finite.

    Attributes:
        time: Simulated time at which divergence was detected [s].
        state: A dictionary describing the state at that time.
    """

    def __init__(self, message: str, time: float = float("nan"), state=None) -> None:
        self.time = time
        self.state = state or {}
        super().__init__(f"t = {time:.6f} s: {message}")


class ResultsError(StewartPinError):
    """A results directory is missing, partial or corrupt."""


class OptionalDependencyError(StewartPinError, ImportError):
    """An optional extra (meshcat for the browser view) is not installed."""


class PluginError(StewartPinError):
    """An installed plugin (a ``stewart_pin.*`` entry point) could not be loaded or is not what
    its group takes, or two parts were registered under one name."""


class LinearisationError(StewartPinError):
    """The closed loop cannot be linearised as asked (a controller without readable internal
    states, an operating point that is not an equilibrium, a bad analysis option)."""


class OperatingPointError(LinearisationError, UnreachablePoseError):
    """The operating point of a linearisation lies outside the workspace (a leg out of its
    stroke, a singular pose) or cannot be held at rest by the valves."""


class CampaignError(StewartPinError):
    """A campaign could not run: its directory holds another campaign, the cluster is
    unreachable, or a case could not be scheduled."""
