"""The sampled closed loop linearised over one controller period, as python-control models.

The controller samples at ``t_k = k T`` and holds its command (ZOH); the plant runs
continuously. With the plant's linearisation ``x' = A x + B_u u + B_w w`` (:mod:`.plant`) and
the controller's ``z' = A_c z + B_x x + B_w' w_m``, ``u = C_c z + D_x x + D_w w_m``
(:mod:`.controller`), one period is exact for a held ``u`` (``Phi = e^{AT}``,
``Gamma_u = int_0^T e^{As} ds B_u``) and, for the ship's continuously varying coordinates,
exact for a first-order hold between samples (``Gamma_0`` and ``Lambda`` from one block
exponential; the state ``xi = x - Lambda w`` makes the model proper). The ship's coordinates
enter twice: ``w_t`` (the true motion: the plant's coupling and the residual) and ``w_m`` (what
the motion sensor reports, from which the reference is built); a sensor's latency ``tau`` and
sample-and-hold at ``f_s`` act only on ``w_m``, exactly in the frequency domain
(``e^{-j omega tau}`` and ``(1 - e^{-j omega / f_s}) f_s / (j omega)``).

The closed loop's state is ``(xi, z)``; its poles ``z_i`` map to ``s_i = ln(z_i) / T``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import control
import numpy as np
from scipy.linalg import expm

from ..errors import LinearisationError
from ..simulation.spec import RunSpec
from .controller import ControllerLinearisation, ControllerModel
from .operating_point import OperatingPoint
from .plant import N_PLANT, POSE, STATE_NAMES, PlantLinearisation, PlantModel

__all__ = [
    "ClosedLoopModel",
    "linearise",
    "settled_controller",
]

DEFAULT_SETTLE = {"adaptive-robust": 20.0}
"""Seconds the loop runs at the operating point before it is linearised (default 1 s): long
enough for the adaptive robust controller's estimates to converge (they are then frozen)."""


def _discretise(A, B_u, B_w, T):
    n, m, p = A.shape[0], B_u.shape[1], B_w.shape[1]
    M = np.zeros((n + m, n + m))
    M[:n, :n], M[:n, n:] = A * T, B_u * T
    E = expm(M)
    phi, gamma_u = E[:n, :n], E[:n, n:]
    N = np.zeros((n + 2 * p, n + 2 * p))
    N[:n, :n], N[:n, n : n + p] = A * T, B_w * T
    N[n : n + p, n + p :] = np.eye(p)
    F = expm(N)
    return phi, gamma_u, F[:n, n : n + p], F[:n, n + p :]


def _static_motion(point: OperatingPoint) -> dict:
    """A ship-motion spec holding the ship still at the operating point's coordinates."""
    names = ("x", "y", "z", "roll", "pitch", "yaw")
    components = [
        {"dof": d, "amplitude": v, "frequency": 0.0, "phase": math.pi / 2}
        for d, v in zip(names, point.ship_coordinates, strict=True)
        if v != 0.0
    ]
    if not components:
        return {"type": "rest", "centre": list(point.centre)}
    return {"type": "sine", "components": components, "centre": list(point.centre)}


def settled_controller(spec: RunSpec, point: OperatingPoint, seconds: float):
    """The spec's controller after ``seconds`` of the full simulator at the operating point
    (perfect sensor, no faults): its state is the closed loop's equilibrium."""
    from ..runner import build_controller
    from ..simulation import Simulator

    settle = spec.replace(
        name="settle",
        duration=max(float(seconds), 10 * spec.step),
        transient=0.0,
        ship_motion=_static_motion(point),
        sensor={},
        faults=(),
        checkpoint_interval=0.0,
    )
    controller = build_controller(settle)
    Simulator(settle, controller).run()
    return controller


@dataclass
class ClosedLoopModel:
    """The linear closed loop at one operating point (see the module docstring).

    Attributes:
        spec, point: What was linearised, where.
        controller_name: The controller's name.
        period: T [s].
        plant: The continuous plant's linearisation. controller: the controller's.
        system: ``control.ss`` (dt = T): inputs ``w_t`` (18) then ``w_m`` (18); outputs the
            residual (6: m, rad), the leg errors ``l - l_d`` (6, m), the command deviation
            (6, mA) and the leg lengths' deviation (6, m).
        loop: ``control.ss`` (dt = T), the loop broken at the valve commands: ``L = -G`` with
            ``G`` from the valves' commands in to the controller's commands out (negative
            feedback convention: the loop closes as ``1 + L``).
        state_names: The names of the closed loop's states.
        latency, sensor_rate: The motion sensor's latency [s] and sample rate [Hz] (0:
            continuous), applied to ``w_m`` in :meth:`ship_response`.
        settled: The controller at its equilibrium (reusable: ``linearise(controller=...)``).
    """

    spec: RunSpec
    point: OperatingPoint
    controller_name: str
    period: float
    plant: PlantLinearisation
    controller: ControllerLinearisation
    system: control.StateSpace
    loop: control.StateSpace
    state_names: tuple[str, ...]
    latency: float = 0.0
    sensor_rate: float = 0.0
    settled: Any = field(default=None, repr=False)

    # ------------------------------------------------------------------ poles
    def poles_z(self) -> np.ndarray:
        """The discrete poles (eigenvalues of the one-period map)."""
        return np.linalg.eigvals(self.system.A)

    def poles(self) -> np.ndarray:
        """The poles ``s = ln(z) / T`` [1/s] (the principal branch; a pole at z = 0, a state
        the next sample overwrites, maps to -inf)."""
        z = self.poles_z().astype(complex)
        with np.errstate(divide="ignore", invalid="ignore"):
            s = np.log(z) / self.period
        return np.where(z == 0, -np.inf, s)

    def is_stable(self) -> bool:
        """All discrete poles inside the unit circle."""
        return bool(np.all(np.abs(self.poles_z()) < 1.0))

    # ------------------------------------------------------------------ frequency response
    def sensor_factor(self, omega: np.ndarray) -> np.ndarray:
        """The motion sensor's latency and sample-and-hold at ``omega`` [rad/s]."""
        omega = np.asarray(omega, dtype=float)
        factor = np.exp(-1j * omega * self.latency)
        if self.sensor_rate > 0.0:
            x = omega / self.sensor_rate
            with np.errstate(invalid="ignore", divide="ignore"):
                hold = np.where(x > 0, (1.0 - np.exp(-1j * x)) / (1j * np.where(x > 0, x, 1)), 1)
            factor = factor * hold
        return factor

    def ship_response(self, omega) -> np.ndarray:
        """(n, 24, 6) complex: the outputs (residual, leg errors, command, leg lengths) per
        unit ship coordinate (x, y, z, roll, pitch, yaw) at ``omega`` [rad/s]."""
        omega = np.atleast_1d(np.asarray(omega, dtype=float))
        A, B, C, D = (np.asarray(m) for m in (self.system.A, self.system.B, self.system.C,
                                               self.system.D))  # fmt: skip
        n = A.shape[0]
        out = np.empty((omega.size, C.shape[0], 6), dtype=complex)
        eye6 = np.eye(6)
        delay = self.sensor_factor(omega)
        for i, w in enumerate(omega):
            W = np.vstack([eye6, 1j * w * eye6, -(w**2) * eye6])  # q, q', q'' per coordinate
            zk = np.exp(1j * w * self.period)
            B_eff = B[:, :18] @ W + (B[:, 18:] @ W) * delay[i]
            D_eff = D[:, :18] @ W + (D[:, 18:] @ W) * delay[i]
            out[i] = C @ np.linalg.solve(zk * np.eye(n) - A, B_eff) + D_eff
        return out


def linearise(
    spec: RunSpec,
    point: OperatingPoint | None = None,
    settle: float | None = None,
    controller=None,
) -> ClosedLoopModel:
    """The closed loop of ``spec`` linearised at ``point`` (default: level ship, neutral pose).

    Args:
        spec: The run spec (plant, payloads, controller, sensor).
        point: The operating point.
        settle: Seconds of simulation at the point before linearising (default
            :data:`DEFAULT_SETTLE`, 1 s otherwise).
        controller: A controller already at its equilibrium (skips the settling run).

    Raises:
        OperatingPointError: the point is outside the workspace.
        LinearisationError: the controller exposes no internal state, or its rate is not a
            whole number of integration steps.
    """
    point = point or OperatingPoint()
    plant_model = PlantModel(spec, point)
    plant = plant_model.linearise()
    if controller is None:
        name = spec.controller.get("name", "adaptive-robust")
        seconds = DEFAULT_SETTLE.get(name, 1.0) if settle is None else settle
        controller = settled_controller(spec, point, seconds)
    if not callable(getattr(controller, "get_state", None)):
        ControllerModel(controller, plant_model, {})  # raises the LinearisationError
    model = ControllerModel(controller, plant_model, controller.get_state())
    ctrl = model.linearise()
    T = model.period
    if abs(T / spec.step - round(T / spec.step)) > 1e-9:
        raise LinearisationError(
            f"the controller period {T} s is not a whole number of integration steps"
        )
    phi, gamma_u, gamma_0, lam = _discretise(plant.A, plant.B_u, plant.B_w, T)
    nz = model.size
    n = N_PLANT + nz
    Dx, Cz, Az, Bzx, Bzw, Dzw = ctrl.D_x, ctrl.C, ctrl.A, ctrl.B_x, ctrl.B_w, ctrl.D_w
    A = np.zeros((n, n))
    A[:N_PLANT, :N_PLANT] = phi + gamma_u @ Dx
    A[:N_PLANT, N_PLANT:] = gamma_u @ Cz
    A[N_PLANT:, :N_PLANT] = Bzx
    A[N_PLANT:, N_PLANT:] = Az
    B = np.zeros((n, 36))
    B[:N_PLANT, :18] = phi @ lam + gamma_0 - lam + gamma_u @ Dx @ lam
    B[:N_PLANT, 18:] = gamma_u @ Dzw
    B[N_PLANT:, :18] = Bzx @ lam
    B[N_PLANT:, 18:] = Bzw
    # outputs: residual, leg errors (l - l_d of the true ship), command deviation
    jac = _leg_error_rows(plant_model)
    C = np.zeros((24, n))
    D = np.zeros((24, 36))
    C[:6, :N_PLANT] = plant.C_residual
    D[:6, :18] = plant.C_residual @ lam + plant.D_residual
    C[6:12, :N_PLANT] = jac["x"]
    D[6:12, :18] = jac["x"] @ lam + jac["w"]
    C[12:18, :N_PLANT], C[12:18, N_PLANT:] = Dx, Cz
    D[12:18, :18], D[12:18, 18:] = Dx @ lam, Dzw
    C[18:, :N_PLANT] = jac["x"]
    D[18:, :18] = jac["x"] @ lam
    system = control.ss(A, B, C, D, dt=T)
    G_A = np.zeros((n, n))
    G_A[:N_PLANT, :N_PLANT] = phi
    G_A[N_PLANT:, :N_PLANT] = Bzx
    G_A[N_PLANT:, N_PLANT:] = Az
    G_B = np.zeros((n, 6))
    G_B[:N_PLANT] = gamma_u
    G_C = np.hstack([Dx, Cz])
    loop = control.ss(G_A, G_B, -G_C, np.zeros((6, 6)), dt=T)
    from ..ship import sensor_params_from_spec

    sensor = sensor_params_from_spec(spec.sensor, "sensor")  # a preset's figures, units read
    return ClosedLoopModel(
        spec=spec,
        point=point,
        controller_name=getattr(controller, "name", type(controller).__name__),
        period=T,
        plant=plant,
        controller=ctrl,
        system=system,
        loop=loop,
        state_names=(*STATE_NAMES, *(f"controller.{s}" for s in ctrl.names)),
        latency=float(sensor.latency),
        sensor_rate=float(sensor.sample_rate),
        settled=controller,
    )


def _leg_error_rows(plant_model: PlantModel) -> dict[str, np.ndarray]:
    """d(l - l_d)/dx and d(l - l_d)/dw (central differences, steps 1e-6)."""
    from ..reference import ReferenceGenerator

    generator = ReferenceGenerator(plant_model.spec.platform, check_stroke=False)
    eq = plant_model.equilibrium
    h = 1e-6
    rows_x = np.zeros((6, N_PLANT))
    from ..kinematics import leg_jacobian

    rows_x[:, POSE] = leg_jacobian(plant_model.spec.platform.geometry, eq.pose_platform_in_ship)
    rows_w = np.zeros((6, 18))
    for j in range(18):
        e = np.zeros(18)
        e[j] = h
        plus = generator(plant_model.ship_at(e)).leg_lengths
        minus = generator(plant_model.ship_at(-e)).leg_lengths
        rows_w[:, j] = -(plus - minus) / (2 * h)
    return {"x": rows_x, "w": rows_w}
