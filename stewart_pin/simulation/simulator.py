"""The closed loop: ship motion -> sensor -> reference -> controller (sampled, ZOH) -> valves ->
hydraulic plant -> actuator forces -> closed-chain dynamics on the moving ship -> new state.

State integrated: the platform's pose relative to the ship (``pin.SE3``), its twist ``xi``
(ship axes) and the hydraulic state of the six legs (pressures, spools). The tree's
configuration is rebuilt from the pose at every evaluation, so the six loops stay closed to
rounding (the loop residual Pinocchio computes is recorded; it stays near 1e-15 m).

Integrator: classical RK4 with a fixed step (default 0.5 ms). The pose moves with the stage
twists through the exponential map in ship axes; the rotations per step are about 1e-4 rad, so
the Lie-group commutator corrections are far below what is measured. The configuration-
dependent mechanism terms (``M_p^-1`` and the bias ``b_p`` of
:meth:`StewartDynamics.mass_and_bias`: Coriolis, gravity, ship coupling) are evaluated once per
step, at its start, and extrapolated linearly to the RK4 stages from the previous step's values
(second order in these slowly varying terms); the actuator forces, the leg lengths and rates and
the hydraulics are evaluated at every stage. Measured on the roll case with PID (residuals of
10 mm): halving the step from 1 ms to 0.5 ms changes the residual series by 0.4 um at most, and
from 0.5 ms to 0.25 ms by 0.07 um (``tests/simulation/test_simulator.py`` checks the bound).

The controller runs at its own rate with a zero-order hold; it sees only what a real one sees
(:class:`~stewart_pin.reference.Measurement`).
"""

from __future__ import annotations

import math
import time as wallclock
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import pinocchio as pin

from .._kernels import legs_kernel
from ..dynamics import StewartDynamics
from ..errors import SimulationDivergedError, SimulationError, StewartPinError
from ..hydraulics import HydraulicPlant
from ..model import StewartModel
from ..reference import Measurement, Reference, ReferenceGenerator
from ..ship import motion_from_spec, sensor_from_spec
from ..states import ShipState
from ._step import hydraulic_constants, rk4_step
from .metrics import Metrics, compute_metrics
from .results import SERIES, ResultsWriter
from .spec import RunSpec

_ZERO6 = np.zeros(6)
_ZERO66 = np.zeros((6, 6))

__all__ = ["Controller", "Simulator", "SimulationResult", "ValvesClosed"]


class Controller(Protocol):
    """What the simulator needs of a controller (see ``controllers.base``)."""

    rate: float

    def reset(self, measurement: Measurement | None = None) -> None: ...

    def step(self, measurement: Measurement, reference: Reference, dt: float) -> np.ndarray: ...


class ValvesClosed:
    """No control: every valve held at zero current (the legs held by their trapped oil)."""

    def __init__(self, rate: float = 1000.0) -> None:
        self.rate = rate

    def reset(self, measurement: Measurement | None = None) -> None:
        pass

    def step(self, measurement: Measurement, reference: Reference, dt: float) -> np.ndarray:
        return np.zeros(6)

    def signals(self) -> dict[str, np.ndarray]:
        return {}


@dataclass
class SimulationResult:
    """What a run returns (the series are also on disk when a directory was given).

    Attributes:
        spec: The run's input.
        series: Every recorded signal (see :data:`~stewart_pin.simulation.results.SERIES`).
        metrics: The run's figures.
        status: "complete" or "partial".
        reason: Why a partial run stopped ("" when complete).
        events: Supervisor events.
        wall_time: Wall-clock seconds spent integrating.
        directory: The results directory, or None.
    """

    spec: RunSpec
    series: dict[str, np.ndarray]
    metrics: Metrics
    status: str
    reason: str
    events: list[dict[str, Any]]
    wall_time: float
    directory: Path | None

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall-clock second."""
        return float(self.series["time"][-1]) / self.wall_time if self.wall_time > 0 else math.inf


def _pose_error(pose_desired: pin.SE3, pose: pin.SE3) -> np.ndarray:
    """(dx, dy, dz) in world axes [m] and roll, pitch, yaw of R_d^T R [rad]."""
    out = np.empty(6)
    out[:3] = pose.translation - pose_desired.translation
    out[3:] = pin.rpy.matrixToRpy(pose_desired.rotation.T @ pose.rotation)
    return out


def _pose_vector(pose: pin.SE3) -> np.ndarray:
    out = np.empty(6)
    out[:3] = pose.translation
    out[3:] = pin.rpy.matrixToRpy(pose.rotation)
    return out


class Simulator:
    """One closed-loop run of the platform on a moving ship.

    Args:
        spec: The run's input.
        controller: The controller (anything with ``rate``, ``reset`` and ``step``); the
            composition root (:mod:`stewart_pin.runner`) builds it from ``spec.controller``.
        supervisor: Optional supervisor (see :mod:`stewart_pin.simulation.supervisor`).
        faults: Optional fault injector (see :mod:`stewart_pin.simulation.faults`).
        lock_legs: Hold every leg at its initial length, rigidly (a kinematic lock: the
            platform then moves exactly with the ship; the hydraulics are not integrated).
    """

    def __init__(
        self,
        spec: RunSpec,
        controller: Controller,
        supervisor: Any | None = None,
        faults: Any | None = None,
        lock_legs: bool = False,
    ) -> None:
        self.spec = spec
        self.lock_legs = lock_legs
        self.controller = controller
        self.supervisor = supervisor
        self.faults = faults
        params = spec.platform
        self.plant_model = StewartModel(params.with_payload(spec.plant_payload))
        self.dynamics = StewartDynamics(self.plant_model)
        self.hydraulics = HydraulicPlant(spec.hydraulics)
        self.motion = motion_from_spec(spec.ship_motion)
        self.sensor = sensor_from_spec(spec.sensor)
        self.reference = ReferenceGenerator(params, check_stroke=False)
        rate = float(getattr(controller, "rate", 1000.0))
        if not (math.isfinite(rate) and rate > 0):
            raise SimulationError(f"controller rate must be a positive number of Hz, got {rate}")
        period = 1.0 / rate
        ratio = period / spec.step
        if abs(ratio - round(ratio)) > 1e-6 or round(ratio) < 1:
            raise SimulationError(
                f"the controller period {period * 1e3:.4g} ms must be a whole number of "
                f"integration steps ({spec.step * 1e3:.4g} ms)"
            )
        self.substeps = int(round(ratio))
        self.controller_period = period
        out_ratio = 1.0 / (spec.output_rate * spec.step)
        self.output_every = max(1, int(round(out_ratio)))
        geometry = params.geometry
        self._base = geometry.base_hinges_in_ship
        self._top = geometry.platform_hinges_in_platform
        self._length_min = params.legs.length_min
        self._length_max = params.legs.length_max
        self.pose_platform_in_world = self.reference.pose_platform_in_world
        self._neutral = self.plant_model.neutral_pose()
        self._loop_data = self.plant_model.create_data()
        self._hyd_constants = hydraulic_constants(self.hydraulics)
        self._neutral_translation = self._neutral.translation.copy()
        self._last_loop_residual: float | None = None
        self._imax = self.hydraulics.params.rated_current

    # ------------------------------------------------------------------ one step
    def _rk4(self, pose, xi, hyd, u, ship_q, ship_v, ship_a, h):
        """One RK4 step (compiled, :func:`~stewart_pin.simulation._step.rk4_step`)."""
        mass, bias, _ = self.dynamics.mass_and_bias(pose, xi, ship_q, ship_v, ship_a)
        mass_inv = np.linalg.inv(mass)
        if self._previous is None:
            mass_inv_rate, bias_rate = _ZERO66, _ZERO6
        else:
            mass_inv_rate = (mass_inv - self._previous[0]) / h
            bias_rate = (bias - self._previous[1]) / h
        self._previous = (mass_inv, bias)
        u_sat = np.clip(np.asarray(u, dtype=float), -self._imax, self._imax)
        rotation, translation, new_xi, new_hyd, lengths, rates, force = rk4_step(
            self._base,
            self._top,
            pose.rotation,
            pose.translation,
            xi,
            hyd,
            u_sat,
            mass_inv,
            bias,
            h,
            self._length_min,
            self._hyd_constants,
            mass_inv_rate,
            bias_rate,
        )
        return pin.SE3(rotation, translation), new_xi, new_hyd, lengths, rates, force

    # ------------------------------------------------------------------ initial state
    def initial_state(self) -> tuple[pin.SE3, np.ndarray, np.ndarray]:
        """The platform on its reference at t = 0, the oil holding the forces that needs."""
        ship0 = self.motion.state(0.0)
        desired = self.reference.platform_state(ship0)
        forces = self.dynamics.inverse_dynamics(desired, ship0)
        lengths = self.plant_model.tree_map(
            desired.pose_platform_in_ship, desired.twist, ship0.pose_ship_in_world
        ).legs.lengths
        hyd, _ = self.hydraulics.hold_state(forces, lengths - self._length_min)
        return desired.pose_platform_in_ship, desired.twist.vector.copy(), hyd

    # ------------------------------------------------------------------ the loop
    def run(
        self,
        directory: str | Path | None = None,
        progress: bool | Callable[[float], None] = False,
        keep_series: bool = True,
    ) -> SimulationResult:
        """Integrate the closed loop for ``spec.duration``.

        Args:
            directory: Where to write the results (streamed; see
                :mod:`stewart_pin.simulation.results`); None keeps them in memory only.
            progress: True for a tqdm progress bar, or a callable given the simulated time.
            keep_series: Also return the series in memory (always True without a directory).

        Raises:
            SimulationDivergedError: the state left its physical bounds; with a directory,
                the results written so far are kept and marked partial first.
        """
        spec = self.spec
        writer = ResultsWriter(directory, spec.to_toml_string()) if directory else None
        memory: dict[str, list] = {name: [] for name in SERIES}
        events: list[dict[str, Any]] = []
        n_steps = int(round(spec.duration / spec.step))
        h = spec.step
        bar = None
        if progress is True:
            from tqdm import tqdm

            bar = tqdm(total=n_steps, unit="step", desc=spec.name, leave=False)
        callback = progress if callable(progress) else None
        status, reason = "complete", ""
        error: BaseException | None = None
        start = wallclock.perf_counter()
        pose, xi, hyd = self.initial_state()
        if self.lock_legs:
            xi = np.zeros(6)
        self._previous = None
        u = np.zeros(6)
        ship0 = self.motion.state(0.0)
        _, lengths0, *_ = legs_kernel(
            self._base, self._top, pose.rotation, pose.translation, _ZERO6
        )
        pressures0 = np.stack([hyd[self.hydraulics.P1], hyd[self.hydraulics.P2]], axis=1)
        # the controller starts from what it measures (a bumpless start: the loop was holding)
        self.controller.reset(
            Measurement(
                0.0,
                lengths0,
                pressures0,
                ship0,
                valve_currents=hyd[self.hydraulics.spool].copy(),
            )
        )
        chunk = 2000
        lengths = rates = force = None
        time_now = 0.0
        try:
            for block in range(0, n_steps, chunk):
                count = min(chunk, n_steps - block)
                times = (block + np.arange(count)) * h
                ship = self.motion.sample(times)
                quats = _quaternions(ship.rotation)
                for j in range(count):
                    step = block + j
                    time_now = times[j]
                    if step % self.substeps == 0:
                        u = self._control(time_now, pose, hyd, ship, j)
                    ship_q = np.concatenate([ship.position[j], quats[j]])
                    ship_v, ship_a = ship.twist[j], ship.acceleration[j]
                    if self.lock_legs:
                        new_pose, new_xi, new_hyd = pose, xi, hyd
                        _, lengths, *_ = legs_kernel(
                            self._base, self._top, pose.rotation, pose.translation, xi
                        )
                        rates, force = _ZERO6, self.hydraulics.force(hyd, lengths, _ZERO6)
                    else:
                        new_pose, new_xi, new_hyd, lengths, rates, force = self._rk4(
                            pose, xi, hyd, u, ship_q, ship_v, ship_a, h
                        )
                    if step % self.output_every == 0:
                        sample = self._sample(
                            time_now,
                            pose,
                            hyd,
                            u,
                            ship,
                            j,
                            ship_q,
                            lengths,
                            rates,
                            force,
                            loop=(step % (50 * self.output_every) == 0),
                        )
                        if writer is not None:
                            writer.append(sample)
                        if writer is None or keep_series:
                            for name, value in sample.items():
                                memory[name].append(value)
                    pose, xi, hyd = new_pose, new_xi, new_hyd
                    self._check(time_now + h, pose, xi, hyd)
                    if callback is not None:
                        callback(time_now + h)
                if bar is not None:
                    bar.update(count)
        except KeyboardInterrupt as interrupt:
            status, reason, error = "partial", f"interrupted at t = {time_now:.4f} s", interrupt
        except SimulationDivergedError as diverged:
            status, reason, error = "partial", str(diverged), diverged
        except StewartPinError as failure:
            status, reason = "partial", f"t = {time_now:.4f} s: {failure}"
            error = SimulationDivergedError(str(failure), time_now, {})
        finally:
            if bar is not None:
                bar.close()
        wall = wallclock.perf_counter() - start
        series = (
            writer.read_series()
            if writer is not None and not keep_series
            else {name: np.asarray(values, dtype=float) for name, values in memory.items()}
        )
        if series["time"].size == 0:
            if writer is not None:
                writer.close(None, events, "partial", reason=reason or "no sample written")
            if error is not None:
                raise error
            raise SimulationError("the run wrote no sample (duration shorter than one step?)")
        window = min(spec.transient, 0.5 * float(series["time"][-1]))
        metrics = compute_metrics(
            series,
            window,
            self.hydraulics.params.rated_current,
            (self._length_min, self._length_max),
        )
        if writer is not None:
            writer.close(
                metrics.to_dict(),
                events,
                status,
                reason=reason,
                simulated_time=float(series["time"][-1]),
                wall_time=wall,
            )
        if error is not None:
            raise error
        return SimulationResult(
            spec,
            series,
            metrics,
            status,
            reason,
            events,
            wall,
            Path(directory) if directory else None,
        )

    def _control(self, time_now: float, pose: pin.SE3, hyd: np.ndarray, ship, j) -> np.ndarray:
        """One controller sample: measure, build the reference, step the controller."""
        if self.sensor.is_perfect:
            measured_ship = ShipState(
                pin.SE3(ship.rotation[j], ship.position[j]),
                pin.Motion(ship.twist[j]),
                pin.Motion(ship.acceleration[j]),
            )
        else:
            measured_ship = self.sensor.measure(time_now, self.motion)
        _, lengths, *_ = legs_kernel(self._base, self._top, pose.rotation, pose.translation, _ZERO6)
        pressures = np.stack([hyd[self.hydraulics.P1], hyd[self.hydraulics.P2]], axis=1)
        measurement = Measurement(
            time_now,
            lengths,
            pressures,
            measured_ship,
            valve_currents=hyd[self.hydraulics.spool].copy(),
        )
        reference = self.reference(measured_ship)
        u = np.asarray(self.controller.step(measurement, reference, self.controller_period))
        if u.shape != (6,) or not math.isfinite(u.sum()):
            raise SimulationDivergedError(
                f"the controller returned {u.tolist()} (expected six finite currents in mA)",
                time_now,
            )
        return u

    def _sample(
        self, time_now, pose, hyd, u, ship, j, ship_q, lengths, rates, force, loop: bool
    ) -> dict[str, Any]:
        """One output sample of the state at the start of the step just taken."""
        pose_ship = pin.SE3(ship.rotation[j], ship.position[j])
        pose_world = pose_ship * pose
        locked = pose_ship * self._neutral
        desired_pose = pose_ship.actInv(self.pose_platform_in_world)
        _, desired_lengths, *_ = legs_kernel(
            self._base, self._top, desired_pose.rotation, desired_pose.translation, _ZERO6
        )
        if loop or self._last_loop_residual is None:
            q = self.plant_model.tree_map_raw(pose, _ZERO6, ship_q).q
            position_residual, _, _ = self.plant_model.loop_residuals(self._loop_data, q)
            self._last_loop_residual = float(np.abs(position_residual).max())
        return {
            "time": time_now,
            "ship_pose": np.concatenate([ship.position[j], ship.rpy[j]]),
            "residual": _pose_error(self.pose_platform_in_world, pose_world),
            "ship_at_platform": _pose_error(self.pose_platform_in_world, locked),
            "platform_pose_in_ship": _pose_vector(pose),
            "leg_lengths": lengths,
            "leg_lengths_desired": desired_lengths,
            "leg_rates": rates,
            "currents": np.clip(u, -self._imax, self._imax),
            "pressures": hyd[self.hydraulics.pressures].copy(),
            "forces": force,
            "loop_residual": self._last_loop_residual,
            "mode": 0.0,
        }

    def _check(self, time_now: float, pose: pin.SE3, xi: np.ndarray, hyd: np.ndarray) -> None:
        """Divergence: non-finite state, a runaway twist, or the platform far from neutral."""
        translation = pose.translation
        if not math.isfinite(xi.sum() + hyd.sum() + translation.sum()):
            raise SimulationDivergedError(
                "the state became non-finite (step too large for the plant, or a bad command)",
                time_now,
                {"xi": xi.tolist()},
            )
        if np.abs(xi).max() > 20.0:
            raise SimulationDivergedError(
                f"the platform's twist reached {np.abs(xi).max():.3g} (bound 20 m/s, rad/s)",
                time_now,
                {"xi": xi.tolist()},
            )
        offset = np.abs(translation - self._neutral_translation).max()
        if offset > 1.0:
            raise SimulationDivergedError(
                f"the platform moved {offset:.3g} m from neutral (bound 1 m)",
                time_now,
                {"translation": translation.tolist()},
            )


def _quaternions(rotations: np.ndarray) -> np.ndarray:
    """(n, 4) quaternions (x, y, z, w) of (n, 3, 3) rotation matrices."""
    out = np.empty((rotations.shape[0], 4))
    for i, rotation in enumerate(rotations):
        out[i] = pin.Quaternion(rotation).coeffs()
    return out
