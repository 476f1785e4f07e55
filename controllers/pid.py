"""PID (Eq. 49) and PID with velocity feedforward, the paper's baselines.

With the leg tracking error ``e = x1 - x1d = l - l_d`` (a positive error is a leg too long), the
paper's law is

    u_pid = -K_p e - K_I int(e) dt - K_d de/dt                                      (Eq. 49)

in mA, so a positive current extends the leg. Table 2: ``K_p = 100 mA/m``, ``K_I = 70 mA/(m s)``,
``K_d = 1e-7 mA s/m`` (state units: lengths in m, time in s, current in mA; ``K_d`` is
numerically nil). ``de/dt = v_hat - l_dot_d`` with ``v_hat`` the observer's leg rate. The
integral is the rectangle rule including the current sample, ``z_k = z_(k-1) + dt e_k``,
clamped so that ``|K_I z| <= anti_windup_current`` (anti-windup; the paper states none).

**Velocity feedforward** (``"pid-ff"``). A leg following the reference at ``l_dot_d`` needs the
cap-side flow ``Q1 = A1 l_dot_d``; the valve passes ``Q1 = K0 f(p_L) u`` (Eq. 7, the design
model), so

    u_ff = c_ff A1 l_dot_d / (K0 f(p_L))

with ``f`` on the branch of sign(l_dot_d) at the load pressure ``p_L = P1 - n P2`` (the flow
gain falls as the load pressure rises: at the 21 t static load ``f ~ 0.68`` extending, ``~ 1.02``
retracting), floored at ``DesignModel.min_flow_factor``; ``c_ff`` = ``feedforward_scale``
(default 1). The feedback then only has to correct the error, not generate the motion: the PI
loop's velocity lag (``e ~ l_dot_d / (K_p K0 f / A1)``, millimetres in the roll case) disappears
to first order; leakage ``C_lc P_L`` and valve-model errors are left to the integral.

*Which p_L.* By default (``feedforward_pressure = "filtered"``) ``p_L`` is the measured load
pressure through a first-order low-pass of time constant 2 s, not the measured value itself.
With the raw measurement the feedforward closes a loop from pressure to flow: the valve's flow
at a fixed current falls as ``p_L`` rises (its flow-pressure coefficient, the main damping of
the hydraulic-mechanical modes), and ``u_ff ~ 1 / f(p_L)`` cancels exactly that for the
feedforward flow, so the 3 Hz surge-pitch mode that the PI loop already holds near its stability
limit gets less damping and a larger limit cycle. Full simulator, metrics after half the run
(roll-sine 12 s; heave-sine 8 s), residual amplitude [mm]:

========================  ===========  ============
controller                roll-sine Y  heave-sine Z
========================  ===========  ============
pid                       7.5          26.1
pid-ff, measured p_L      12.3         25.6
pid-ff, p_L at the start  4.1          not run
pid-ff, filtered 0.5 s    6.0          not run
pid-ff, filtered 2 s      4.5          6.0
pid-ff, f = 0.8 fixed     5.0          not run
========================  ===========  ============

and the 3 Hz band of the leg error (roll-sine) is 1.5-2.1 mm rms with PID, 2.6-4.0 mm with the
measured ``p_L``, 1.1-1.4 mm at the start's ``p_L``. The flow-gain correction only needs the
slow part of ``p_L`` (the load the pose and payload set), which the low-pass keeps.
``feedforward_pressure = "measured"`` is the raw form.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from stewart_pin.hydraulics.design_model import DesignModel
from stewart_pin.params.base import Params, option, quantity
from stewart_pin.reference import Measurement, Reference

from ._pid_kernels import (
    ROW_E,
    ROW_E_DOT,
    ROW_LOAD_PRESSURE,
    ROW_U,
    ROW_U_FEEDBACK,
    ROW_U_FEEDFORWARD,
    ROW_U_SAT,
    ROW_VELOCITY,
    ROWS,
    SAVED_SIZE,
    PidBlock,
    PidConstants,
    PidState,
    pid_interval,
)
from .base import DEFAULT_RATE, BaseController, CompiledLaw
from .filters import VelocityObserverParams, tracker_gains
from .state import StateField, optional_field

if TYPE_CHECKING:
    from .registry import ControllerContext

__all__ = ["PIDGains", "PIDSpec", "PIDController", "build_pid"]


@dataclass(frozen=True, eq=False)
class PIDGains(Params):
    """Gains of Eq. (49) (Table 2 defaults), per leg, in mA and SI state units."""

    kp: float = quantity(100.0, unit="mA/m", doc="proportional gain K_p", min=0.0)
    ki: float = quantity(70.0, unit="mA/(m s)", doc="integral gain K_I", min=0.0)
    kd: float = quantity(1e-7, unit="mA s/m", doc="derivative gain K_d", min=0.0)
    anti_windup_current: float = quantity(
        10.0,
        unit="mA",
        doc="clamp of the integral term |K_I int(e)|",
        min=0.0,
        min_exclusive=True,
    )
    feedforward_scale: float = quantity(
        1.0, unit="1", doc="c_ff, scale of the velocity feedforward (pid-ff only)", min=0.0
    )
    feedforward_pressure: str = option(
        "filtered",
        doc="load pressure in the feedforward's f(p_L): 'filtered' (first-order low-pass of "
        "the measured p_L) or 'measured' (as measured; excites the hydraulic mode)",
        choices=("filtered", "measured"),
    )
    feedforward_pressure_time_constant: float = quantity(
        2.0,
        unit="s",
        doc="time constant of the low-pass on p_L for the feedforward's f(p_L)",
        min=0.0,
        min_exclusive=True,
    )


@dataclass(frozen=True, eq=False)
class PIDSpec(Params):
    """Spec of a PID controller: ``name = "pid"`` or ``"pid-ff"``."""

    name: str = option("pid", doc="controller name", choices=("pid", "pid-ff"))
    rate: float = quantity(DEFAULT_RATE, unit="Hz", doc="sample rate", min=0.0, min_exclusive=True)
    gains: PIDGains = option(PIDGains(), doc="PID gains")
    observer: VelocityObserverParams = option(VelocityObserverParams(), doc="leg-velocity observer")


class PIDController(BaseController):
    """PID of Eq. (49), optionally with the valve-model velocity feedforward.

    Args:
        gains: :class:`PIDGains` (Table 2 by default).
        feedforward: add ``u_ff`` (the ``"pid-ff"`` controller).
        design: hydraulic design model (flow gain for the feedforward, saturation).
        observer: leg-velocity observer settings.
        rate: sample rate [Hz].
    """

    def __init__(
        self,
        gains: PIDGains | None = None,
        *,
        feedforward: bool = False,
        design: DesignModel | None = None,
        observer: VelocityObserverParams | None = None,
        rate: float = DEFAULT_RATE,
    ) -> None:
        super().__init__(design=design, observer=observer, rate=rate)
        self.gains = gains if gains is not None else PIDGains()
        self.feedforward = bool(feedforward)
        self.name = "pid-ff" if self.feedforward else "pid"
        g = self.gains
        self._integral_limit = g.anti_windup_current / g.ki if g.ki > 0.0 else np.inf
        self._reset_state()

    def _reset_state(self) -> None:
        self.integral = np.zeros(6)
        self.feedforward_pressure: np.ndarray | None = None  # low-passed p_L [Pa]

    def _own_state_schema(self) -> dict[str, StateField]:
        six = StateField((6,))
        return {
            "integral": six,
            "feedforward_pressure": six,
            "feedforward_pressure_set": StateField((), "bool"),
        }

    def _get_own_state(self) -> dict[str, Any]:
        pressure, pressure_set = optional_field(self.feedforward_pressure)
        return {
            "integral": self.integral,
            "feedforward_pressure": pressure,
            "feedforward_pressure_set": pressure_set,
        }

    def _set_own_state(self, state: dict[str, np.ndarray]) -> None:
        self.integral = state["integral"]
        self.feedforward_pressure = (
            state["feedforward_pressure"] if bool(state["feedforward_pressure_set"]) else None
        )

    def reset(self, measurement: Measurement | None = None) -> None:
        """Forget all internal state; with a measurement, start bumpless.

        A loop that has been holding its load has an integral term equal to the current that
        makes up for the leakage at that load pressure. With a measurement the integral starts
        there (clamped by the anti-windup limit), so that switching the controller on does not
        let the load sag: at the valves' measured spool positions when the measurement has
        them, else at the design model's ``u_hold = C_lc p_L / (K0 f(p_L))``.
        """
        super().reset(measurement)
        if measurement is None or self.gains.ki == 0.0:
            return
        spools = measurement.valve_currents
        if spools is not None and np.shape(spools) == (6,) and np.isfinite(spools).all():
            hold = np.asarray(spools, dtype=float)
        else:
            pressures = np.asarray(measurement.chamber_pressures, dtype=float)
            if pressures.shape != (6, 2) or not np.isfinite(pressures).all():
                return  # the first step reports the bad measurement
            load_pressure = pressures[:, 0] - self._n * pressures[:, 1]
            hold = self.design.current_for_rate(np.zeros(6), np.zeros(6), load_pressure)
        lim = self._integral_limit
        self.integral = np.clip(-hold / self.gains.ki, -lim, lim)

    def to_spec(self) -> dict[str, Any]:
        spec = PIDSpec(
            name=self.name, rate=self.rate, gains=self.gains, observer=self.observer_params
        )
        return spec.to_dict()

    def feedforward_current(self, ld_dot: np.ndarray, load_pressure: np.ndarray) -> np.ndarray:
        """u_ff = c_ff A1 l_dot_d / (K0 f(p_L)) [mA] (unsaturated)."""
        d = self.design
        f = self.flow_factor(load_pressure, ld_dot)
        return self.gains.feedforward_scale * d.piston_area * ld_dot / (d.flow_coefficient * f)

    def _filtered_pressure(self, load_pressure: np.ndarray, dt: float) -> np.ndarray:
        """First-order low-pass of p_L (exact for a held input), starting at the first sample."""
        previous = self.feedforward_pressure
        if previous is None:
            self.feedforward_pressure = load_pressure.copy()
        else:
            k = -math.expm1(-dt / self.gains.feedforward_pressure_time_constant)
            self.feedforward_pressure = previous + k * (load_pressure - previous)
        return self.feedforward_pressure

    def _control(
        self,
        measurement: Measurement,
        reference: Reference,
        dt: float,
        lengths: np.ndarray,
        velocity: np.ndarray,
        load_pressure: np.ndarray,
    ) -> np.ndarray:
        g = self.gains
        ld_dot = np.asarray(reference.leg_rates, dtype=float)
        e = lengths - np.asarray(reference.leg_lengths, dtype=float)
        e_dot = velocity - ld_dot
        lim = self._integral_limit
        self.integral = np.minimum(np.maximum(self.integral + dt * e, -lim), lim)
        u_fb = -(g.kp * e + g.ki * self.integral + g.kd * e_dot)
        if self.feedforward:
            p_ff = load_pressure
            if g.feedforward_pressure == "filtered":
                p_ff = self._filtered_pressure(load_pressure, dt)
            u_ff = self.feedforward_current(ld_dot, p_ff)
        else:
            u_ff = np.zeros(6)
        self._signals = {
            "e": e,
            "e_dot": e_dot,
            "integral": self.integral.copy(),
            "u_feedback": u_fb,
            "u_feedforward": u_ff,
            "load_pressure": load_pressure,
        }
        if self.feedforward:
            self._signals["feedforward_pressure"] = p_ff.copy()
        return u_fb + u_ff

    # ------------------------------------------------------------------ compiled loop
    def compiled_law(self, dt: float) -> CompiledLaw | None:
        """The law for the simulator's compiled loop (:class:`~controllers.base.CompiledLaw`:
        :func:`~controllers._pid_kernels.pid_interval`, the same arithmetic as
        :meth:`_control`), from the second sample on (the observer started, and with the
        filtered feedforward its load pressure); None before. A subclass or an instance that
        changes a method of the law (:data:`_LAW_METHODS`: :meth:`step`, :meth:`_control`,
        :meth:`_command`, :meth:`_velocity`, :meth:`flow_factor`, :meth:`feedforward_current`,
        :meth:`_filtered_pressure`, :meth:`_after_saturation`) is stepped from Python unless
        it offers its own ``compiled_law``."""
        if self._changes_law(PIDController, _LAW_METHODS):
            return None
        g = self.gains
        filtered = self.feedforward and g.feedforward_pressure == "filtered"
        if filtered and self.feedforward_pressure is None:
            return None
        observer = self._compiled_observer()
        if observer is None:
            return None
        d = self.design
        tracker = self._observer  # (the gains of the Python path's observer)
        alpha, beta = tracker_gains(tracker.bandwidth, tracker.damping, dt)
        constants = PidConstants(
            np.zeros(6), float(g.kp), float(g.ki), float(g.kd), float(self._integral_limit),
            float(g.feedforward_scale * d.piston_area), float(d.flow_coefficient),
            float(d.supply_pressure), float(d.return_pressure / d.supply_pressure), self._n,
            float(d.min_flow_factor),
            float(-math.expm1(-dt / g.feedforward_pressure_time_constant)),
            self.rated_current, alpha, beta / dt, self.feedforward, filtered,
            bool(self.observer_params.reference_feedforward),
        )  # fmt: skip
        # (owned, C-ordered arrays: the compiled samples write them in place)
        self.integral = np.array(self.integral, dtype=float)
        if filtered:
            self.feedforward_pressure = np.array(self.feedforward_pressure, dtype=float)
            pressure = self.feedforward_pressure
        else:
            pressure = np.zeros(6)  # (read by no sample of this law)
        position, rate, previous = observer
        state = PidState(
            position, rate, previous, self._u, self.integral, pressure,
            np.zeros((ROWS, 6)), np.full(1, np.nan), np.zeros(SAVED_SIZE),
        )  # fmt: skip
        return CompiledLaw(pid_interval, constants, state, _no_block,
                           lambda: self._sync_compiled(state))  # fmt: skip

    def _sync_compiled(self, state: PidState) -> None:
        """:class:`~controllers.base.CompiledLaw`'s sync: the last compiled sample's signals
        (those :meth:`_control` and :meth:`~controllers.base.BaseController.step` keep)."""
        if state.last[0] != state.last[0]:  # (NaN: no compiled sample since the last sync)
            return
        w = state.work
        signals = {
            "e": w[ROW_E].copy(),
            "e_dot": w[ROW_E_DOT].copy(),
            "integral": self.integral.copy(),
            "u_feedback": w[ROW_U_FEEDBACK].copy(),
            "u_feedforward": w[ROW_U_FEEDFORWARD].copy(),
            "load_pressure": w[ROW_LOAD_PRESSURE].copy(),
        }
        if self.feedforward:
            signals["feedforward_pressure"] = (
                state.feedforward_pressure.copy()
                if self.gains.feedforward_pressure == "filtered"
                else w[ROW_LOAD_PRESSURE].copy()
            )
        signals["u"] = w[ROW_U_SAT].copy()
        signals["u_unsaturated"] = w[ROW_U].copy()
        signals["velocity_estimate"] = w[ROW_VELOCITY].copy()
        self._signals = signals
        state.last[0] = np.nan


_LAW_METHODS = (
    "step", "_control", "_command", "_velocity", "flow_factor", "feedforward_current",
    "_filtered_pressure", "_after_saturation",
)  # fmt: skip
"""The methods whose arithmetic :func:`~controllers._pid_kernels.pid_sample` copies."""


def _no_block(samples: np.ndarray, references: Any, measured: Any) -> PidBlock:
    """The PID law's block inputs (:attr:`~controllers.base.CompiledLaw.block`): none."""
    return PidBlock()


def build_pid(spec: PIDSpec, context: ControllerContext) -> PIDController:
    """The registered factory of ``"pid"`` and ``"pid-ff"`` (the spec's name chooses)."""
    return PIDController(
        spec.gains,
        feedforward=spec.name == "pid-ff",
        design=context.design,
        observer=spec.observer,
        rate=spec.rate,
    )
