"""The one controller interface, and the machinery every controller shares.

A controller is sampled by the simulator every ``1 / rate`` seconds; its command is held
(zero-order hold) until the next sample. At each sample it gets what a real controller measures
(:class:`~stewart_pin.reference.Measurement`: leg lengths from the displacement sensors, the
chamber pressures, the motion sensor's ship state) and the reference
(:class:`~stewart_pin.reference.Reference`: desired leg lengths, rates and accelerations from
Eq. 14, and the desired platform state they come from), and returns the six valve currents in
mA, saturated at the rated current. A positive current extends the leg.

Leg velocity is never taken from the simulator: every controller runs the observer of
:mod:`controllers.filters` on the measured lengths. A measurement holding NaN or infinity raises
:class:`NonFiniteMeasurementError` (a :class:`~stewart_pin.errors.NonFiniteError` and a
:class:`~stewart_pin.errors.ControllerError`) and leaves the controller's state untouched.

The load pressure of leg ``i`` is ``x3 = P_L = P1 - n P2`` (Eq. 7) from the measured chamber
pressures.
"""

from __future__ import annotations

import abc
import math
from collections.abc import Callable
from typing import Any, NamedTuple, Protocol, runtime_checkable

import numpy as np

from stewart_pin.errors import ControllerError, NonFiniteError, ParameterError
from stewart_pin.hydraulics.design_model import DesignModel
from stewart_pin.reference import Measurement, Reference

from ._base_kernels import checked_load_pressures, saturate
from .filters import SecondOrderTracker, VelocityObserverParams
from .state import StateField, checked_state, copy_state, optional_field

__all__ = [
    "CompiledLaw",
    "Controller",
    "BaseController",
    "NonFiniteMeasurementError",
    "ControllerSpecError",
    "DEFAULT_RATE",
]

DEFAULT_RATE = 1000.0
"""Default sample rate of a controller [Hz]."""


class NonFiniteMeasurementError(NonFiniteError, ControllerError):
    """A measurement or a reference given to a controller holds NaN or infinity."""


class ControllerSpecError(ControllerError, ParameterError):
    """A controller spec is invalid; ``field`` is the dotted path of the offending key."""


class CompiledLaw(NamedTuple):
    """A controller's law for the simulator's compiled loop (the optional
    :meth:`BaseController.compiled_law` of the protocol).

    The simulator runs the plant's steps between its Pinocchio passes in one compiled call;
    a controller that offers this runs its samples inside that call. Without it (a plugin),
    the controller is stepped from Python at every sample, in the same loop.

    Attributes:
        interval: The law's interval kernel (compiled), ``interval(block, call, tree, j0,
            stop, step0, row, evaluate, supply, dt) -> (status, next step, next row)``: the
            steps ``j0 <= j < stop`` of a block with this law's samples, composed from the
            loop's step kernels (:mod:`stewart_pin.simulation._step`; the status a
            :class:`~stewart_pin.simulation._step.LoopStatus`; at a stop for the plant's
            Pinocchio pass, the pass's tree map written into ``tree``, the dynamics' packed
            tree buffers, by :func:`~stewart_pin.simulation._step.mapped_mechanism_due`).
            ``block`` and ``call`` are packed sets (:func:`stewart_pin.packed.pack` of a
            tuple of bundles: four arrays each to unbox a call): ``block`` the block's
            (:data:`~stewart_pin.simulation._step.LOOP_BLOCK_BUNDLES`, then this law's
            :attr:`block`), ``call`` the call's
            (:data:`~stewart_pin.simulation._step.LOOP_CALL_BUNDLES`, then :attr:`constants`
            and :attr:`state`); :func:`~stewart_pin.simulation._step.loop_views` gives the
            loop's views, and the kernel takes its own from their first rows
            (:data:`~stewart_pin.simulation._step.LAW_BLOCK_ROW`, ``LAW_CALL_ROW``)
            with :func:`stewart_pin.packed.unpack`, by name. A sample it cannot take (the
            supervisor would act, a status of the law) is left untouched, and the status
            says so: the simulator then steps the controller from Python on that sample.
        constants: A NamedTuple of what the law reads only (its fields annotated with the
            kinds of :mod:`stewart_pin.packed`, as every bundle below).
        state: A NamedTuple of the controller's own state arrays; the simulator packs a
            copy for the compiled calls and copies it back into these arrays before
            :attr:`sync` (so that :meth:`get_state` sees what the compiled samples did).
        block: ``block(samples, references, measured)``: the law's inputs for one block
            computed ahead (the block's controller samples, their
            :class:`~stewart_pin.reference.ReferenceBlock` and
            :class:`~stewart_pin.simulation._step.MeasuredShip`), a NamedTuple; called once
            per block, and once per plan of the supervisor with the plan's samples and the
            references it composed.
        sync: Take back what the compiled samples changed beyond the arrays (counters, the
            signals of the last sample); the simulator calls it before anything else reads
            or steps the controller.
    """

    interval: Any
    constants: Any
    state: Any
    block: Callable[..., Any]
    sync: Callable[[], None]


@runtime_checkable
class Controller(Protocol):
    """What the simulator needs from a controller.

    Attributes:
        name: The spec name (``"pid"``, ``"pid-ff"``, ``"adaptive-robust"``).
        rate: Sample rate [Hz]; the simulator calls :meth:`step` every ``1 / rate`` s.
    """

    name: str
    rate: float

    def reset(self, measurement: Measurement | None = None) -> None:
        """Forget all internal state; with a measurement, initialise the observers from it."""

    def step(self, measurement: Measurement, reference: Reference, dt: float) -> np.ndarray:
        """The six valve currents [mA], saturated at the rated current, for one sample."""

    def signals(self) -> dict[str, np.ndarray]:
        """Internal signals of the last step, for plots (new arrays each step)."""

    def to_spec(self) -> dict[str, Any]:
        """The spec (a TOML-ready dictionary) that rebuilds this controller."""

    def get_state(self) -> dict[str, np.ndarray]:
        """Everything carried from one sample to the next, as named float64/bool/int64 arrays
        (copies); see :mod:`controllers.state`."""

    def set_state(self, state: dict[str, np.ndarray]) -> None:
        """Restore a :meth:`get_state` result; checks every field first and raises a
        :class:`~controllers.state.ControllerStateError` naming the bad one."""


def _finite(name: str, array: np.ndarray) -> None:
    if not np.isfinite(array).all():
        raise NonFiniteMeasurementError(
            f"{name} holds a non-finite value: {np.asarray(array).tolist()}; no command produced"
        )


class BaseController(abc.ABC):
    """Shared parts: input checks, the velocity observer, load pressure, saturation.

    Args:
        design: The hydraulic design model (Eq. 7); its ``rated_current`` is the saturation and
            its area ratio defines the load pressure. Default: :class:`DesignModel` () (Table 1).
        observer: The leg-velocity observer settings.
        rate: Sample rate [Hz].
    """

    name: str = ""

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if (
            not getattr(cls, "__abstractmethods__", None)
            and cls._control is BaseController._control
            and cls._command is BaseController._command
        ):
            raise TypeError(f"{cls.__name__} must implement _control or _command")

    def __init__(
        self,
        *,
        design: DesignModel | None = None,
        observer: VelocityObserverParams | None = None,
        rate: float = DEFAULT_RATE,
    ) -> None:
        if (
            isinstance(rate, bool)
            or not isinstance(rate, (int, float))
            or not (math.isfinite(rate) and rate > 0.0)
        ):
            raise ControllerSpecError(f"must be a positive number in Hz, got {rate!r}", "rate")
        self.rate = float(rate)
        self.design = design if design is not None else DesignModel()
        self.observer_params = observer if observer is not None else VelocityObserverParams()
        self.rated_current = float(self.design.rated_current)
        self._n = float(self.design.area_ratio)
        self._observer = SecondOrderTracker(
            self.observer_params.bandwidth, self.observer_params.damping
        )
        self._previous_reference_acceleration: np.ndarray | None = None
        self._start_lengths: np.ndarray | None = None
        self._signals: dict[str, np.ndarray] = {}
        self._u = np.zeros(6)

    # ------------------------------------------------------------------ interface
    @property
    def sample_period(self) -> float:
        """1 / rate [s]."""
        return 1.0 / self.rate

    def reset(self, measurement: Measurement | None = None) -> None:
        """Forget all internal state (integrators, estimates, observers).

        With a measurement, the velocity observer starts at its leg lengths; its rate starts at
        the first reference's leg rates (at the first :meth:`step`).
        """
        self._observer.reset()
        self._previous_reference_acceleration = None
        self._signals = {}
        self._u = np.zeros(6)
        self._reset_state()
        self._start_lengths = None if measurement is None else self._lengths(measurement).copy()

    def step(self, measurement: Measurement, reference: Reference, dt: float) -> np.ndarray:
        """The six valve currents [mA] (saturated) for this sample; see the module docstring.

        Raises:
            NonFiniteMeasurementError: NaN or infinity in the measurement or the reference.
            ControllerError: a bad sample period, bad shapes, or a non-finite command.
        """
        if type(dt) is not float or not 0.0 < dt < math.inf:
            if (
                isinstance(dt, bool)
                or not isinstance(dt, (int, float))
                or not (math.isfinite(dt) and dt > 0.0)
            ):
                raise ControllerError(f"dt must be a positive finite time in s, got {dt!r}")
            dt = float(dt)
        lengths = np.asarray(measurement.leg_lengths, dtype=float)
        pressures = np.asarray(measurement.chamber_pressures, dtype=float)
        l_d = np.asarray(reference.leg_lengths, dtype=float)
        ld_dot = np.asarray(reference.leg_rates, dtype=float)
        ld_ddot = np.asarray(reference.leg_accelerations, dtype=float)
        if (
            lengths.shape != (6,)
            or pressures.shape != (6, 2)
            or l_d.shape != (6,)
            or ld_dot.shape != (6,)
            or ld_ddot.shape != (6,)
        ):
            raise ControllerError(
                "expected leg_lengths (6,), chamber_pressures (6, 2) and reference arrays (6,), "
                f"got {lengths.shape}, {pressures.shape}, {l_d.shape}, {ld_dot.shape}, "
                f"{ld_ddot.shape}"
            )
        # one compiled check of every entry, then the culprit; and x3 = P1 - n P2
        finite, x3 = checked_load_pressures(lengths, pressures, l_d, ld_dot, ld_ddot, self._n)
        if not finite:
            _finite("measured leg lengths", lengths)
            _finite("measured chamber pressures", pressures)
            _finite("reference leg_lengths", l_d)
            _finite("reference leg_rates", ld_dot)
            _finite("reference leg_accelerations", ld_ddot)
        velocity = self._velocity(lengths, ld_dot, ld_ddot, dt)
        u, u_sat = self._command(measurement, reference, dt, lengths, velocity, x3)
        self._u = u_sat
        self._signals["u"] = u_sat
        self._signals["u_unsaturated"] = u
        self._signals["velocity_estimate"] = velocity
        return u_sat.copy()

    def signals(self) -> dict[str, np.ndarray]:
        """Internal signals of the last step (new arrays each step, safe to keep)."""
        return dict(self._signals)

    def compiled_law(self, dt: float) -> CompiledLaw | None:
        """The law for the simulator's compiled loop at the sample period ``dt`` [s]
        (:class:`CompiledLaw`), or None: not offered, or not from the controller's present
        state (before its first sample, say; the simulator asks again later). The default:
        None (the controller is stepped from Python)."""
        return None

    def _changes_law(self, owner: type, names: tuple[str, ...]) -> bool:
        """Whether this controller's class (a subclass of ``owner``) or this instance replaces
        any of the methods ``names`` whose arithmetic ``owner``'s compiled law copies: then
        the compiled kernel would run ``owner``'s law instead of this one, so a
        :meth:`compiled_law` offers none (the controller is stepped from Python) unless the
        subclass offers its own."""
        return any(
            name in vars(self) or getattr(type(self), name) is not getattr(owner, name)
            for name in names
        )

    def _compiled_observer(self) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """The observer's ``(position, rate, previous reference acceleration)`` as arrays of
        the controller's own, for a compiled law to update in place, when the observer runs
        (after the first sample); else None."""
        obs = self._observer
        if (
            not obs.initialized
            or self._start_lengths is not None
            or self._previous_reference_acceleration is None
        ):
            return None
        obs.position = np.array(obs.position, dtype=float)
        obs.rate = np.array(obs.rate, dtype=float)
        self._previous_reference_acceleration = np.array(
            self._previous_reference_acceleration, dtype=float
        )
        self._u = np.array(self._u, dtype=float)
        return obs.position, obs.rate, self._previous_reference_acceleration

    def state_schema(self) -> dict[str, StateField]:
        """The fields of :meth:`get_state`: the observer's, the held output, the subclass's."""
        six, flag = StateField((6,)), StateField((), "bool")
        return {
            "observer_position": six,
            "observer_rate": six,
            "observer_initialized": flag,
            "previous_reference_acceleration": six,
            "previous_reference_acceleration_set": flag,
            "start_lengths": six,
            "start_lengths_set": flag,
            "output": six,
            **self._own_state_schema(),
        }

    def get_state(self) -> dict[str, np.ndarray]:
        """The state carried between samples, as named arrays (copies; see the protocol)."""
        obs = self._observer
        previous, previous_set = optional_field(self._previous_reference_acceleration)
        start, start_set = optional_field(self._start_lengths)
        values = {
            "observer_position": obs.position,
            "observer_rate": obs.rate,
            "observer_initialized": obs.initialized,
            "previous_reference_acceleration": previous,
            "previous_reference_acceleration_set": previous_set,
            "start_lengths": start,
            "start_lengths_set": start_set,
            "output": self._u,
            **self._get_own_state(),
        }
        return copy_state(values, self.state_schema())

    def set_state(self, state: dict[str, np.ndarray]) -> None:
        """Restore :meth:`get_state`'s arrays; nothing changes unless every field is valid.

        Raises:
            ControllerStateError: a missing or unknown field, a wrong shape or dtype, a NaN.
        """
        s = checked_state(state, self.state_schema(), type(self).__name__)
        self._check_own_state(s)
        obs = self._observer
        if bool(s["observer_initialized"]):
            obs.reset(s["observer_position"], s["observer_rate"])
        else:
            obs.reset()
            obs.position, obs.rate = s["observer_position"], s["observer_rate"]
        self._previous_reference_acceleration = (
            s["previous_reference_acceleration"]
            if bool(s["previous_reference_acceleration_set"])
            else None
        )
        self._start_lengths = s["start_lengths"] if bool(s["start_lengths_set"]) else None
        self._u = s["output"]
        self._signals = {}
        self._set_own_state(s)

    @abc.abstractmethod
    def to_spec(self) -> dict[str, Any]:
        """The spec that rebuilds this controller."""

    # ------------------------------------------------------------------ helpers
    def _lengths(self, measurement: Measurement) -> np.ndarray:
        lengths = np.asarray(measurement.leg_lengths, dtype=float)
        if lengths.shape != (6,):
            raise ControllerError(f"leg_lengths must have shape (6,), got {lengths.shape}")
        _finite("measured leg lengths", lengths)
        return lengths

    def _velocity(
        self, lengths: np.ndarray, ld_dot: np.ndarray, ld_ddot: np.ndarray, dt: float
    ) -> np.ndarray:
        """Leg-rate estimate from the observer (the first sample takes the reference rate)."""
        obs = self._observer
        feedforward = self.observer_params.reference_feedforward
        if not obs.initialized:
            start = self._start_lengths
            if start is None:
                obs.reset(lengths, ld_dot)
                self._previous_reference_acceleration = ld_ddot
                return obs.rate.copy()
            obs.reset(start, ld_dot)
            self._start_lengths = None
        previous = self._previous_reference_acceleration
        self._previous_reference_acceleration = ld_ddot
        if not feedforward:
            obs.update(lengths, dt)
        elif previous is None:
            obs.update(lengths, dt, ld_ddot)
        else:  # the mean of the reference acceleration over the sample
            obs.update_mean_input(lengths, dt, previous, ld_ddot)
        return obs.rate.copy()

    def flow_factor(self, load_pressure: np.ndarray, flow: np.ndarray) -> np.ndarray:
        """f(p_L) of Eq. (7) on the branch of sign(flow), floored at the design model's minimum.

        ``sqrt(1 - p_L - n p_r)`` for flow >= 0, ``sqrt(n + p_L - p_r)`` otherwise (``p = P /
        p_s``); the same as :meth:`DesignModel.flow_factor` with its ``min_flow_factor`` floor.
        """
        d = self.design
        pl = load_pressure / d.supply_pressure
        pr = d.return_pressure / d.supply_pressure
        extend = np.sqrt(np.maximum(1.0 - pl - self._n * pr, 0.0))
        retract = np.sqrt(np.maximum(self._n + pl - pr, 0.0))
        return np.maximum(np.where(flow >= 0.0, extend, retract), d.min_flow_factor)

    def _reset_state(self) -> None:
        """Subclasses: forget integrators and estimates."""
        return None

    def _own_state_schema(self) -> dict[str, StateField]:
        """Subclasses: the fields of their own state (integrators, estimates, flags)."""
        return {}

    def _get_own_state(self) -> dict[str, Any]:
        """Subclasses: the values of :meth:`_own_state_schema`'s fields."""
        return {}

    def _set_own_state(self, state: dict[str, np.ndarray]) -> None:
        """Subclasses: take their fields from a checked state (arrays already copied)."""
        return None

    def _check_own_state(self, state: dict[str, np.ndarray]) -> None:
        """Subclasses: refuse (``ControllerStateError``) a checked state whose values do not
        fit, before anything is changed."""
        return None

    def _command(
        self,
        measurement: Measurement,
        reference: Reference,
        dt: float,
        lengths: np.ndarray,
        velocity: np.ndarray,
        load_pressure: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """``(u, u_sat)``: the unsaturated command [mA] of :meth:`_control` and the saturated
        one, after which :meth:`_after_saturation` runs (a subclass may do all three at once).

        Raises:
            ControllerError: a non-finite command (nothing updated after the law).
        """
        u = np.asarray(
            self._control(measurement, reference, dt, lengths, velocity, load_pressure),
            dtype=float,
        )
        if u.shape != (6,):
            raise ControllerError(f"{self.name}: the control law gave {u.shape} currents, not 6")
        u_sat, finite = saturate(u, self.rated_current)
        if not finite:
            raise ControllerError(f"{self.name}: the control law gave a non-finite command {u}")
        self._after_saturation(u_sat, dt)
        return u, u_sat

    def _control(
        self,
        measurement: Measurement,
        reference: Reference,
        dt: float,
        lengths: np.ndarray,
        velocity: np.ndarray,
        load_pressure: np.ndarray,
    ) -> np.ndarray:
        """The unsaturated command [mA] (subclasses: this, or the whole :meth:`_command`)."""
        raise NotImplementedError(f"{type(self).__name__} implements neither _control nor _command")

    def _after_saturation(self, u: np.ndarray, dt: float) -> None:
        """Subclasses: updates that need the applied (saturated) command."""
        return None
