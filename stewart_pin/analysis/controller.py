"""The controller's sample as a map of its internal state, linearised by central differences.

One sample: ``(z_k, x_k, w_k) -> (u_k, z_k+1)`` with ``z`` the controller's float states
(``get_state`` / ``set_state``, see :mod:`controllers.state`), ``x`` the plant's perturbation
(:mod:`.plant`: the controller measures the leg lengths, the chamber pressures and the spools'
positions) and ``w`` the ship coordinates the motion sensor reports (the reference is built
from them, Eq. 14). Flags (bool and int fields) are held; a float field whose ``<name>_set``
flag is false is held at zero; the fields in ``frozen`` (the adaptive robust controller's
parameter estimates) are held at their converged values.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import LinearisationError
from ..reference import Measurement, ReferenceGenerator
from .finite_differences import FiniteDifference, jacobian
from .plant import N_PLANT, STATE_SCALES, PlantModel

__all__ = [
    "ControllerModel",
    "ControllerLinearisation",
]

FROZEN_FIELDS: dict[str, tuple[str, ...]] = {
    "adaptive-robust": ("theta_hat", "friction_hat"),
}
"""Per controller name, the states linearised as constants (slow parameter estimates)."""

_FIELD_SCALES = {"integral": 1e-4, "output": 1e-2, "feedforward_pressure": 1e5,
                 "disturbance_hat": 1e-2, "command_filter": 1e3}  # fmt: skip
"""Typical sizes of the controller states' perturbations (default 1e-3)."""


@dataclass(frozen=True)
class ControllerLinearisation:
    """``z' = A z + B_x x + B_w w``, ``u = C z + D_x x + D_w w`` (u: deviation in mA).

    Attributes:
        names: The name of each entry of ``z`` (``field[index]``).
        differences: The finite-difference Jacobians (steps, error estimates).
        fixed_point_error: ``|z' - z|`` and ``|u - u_hold|`` at the operating point.
    """

    A: np.ndarray
    B_x: np.ndarray
    B_w: np.ndarray
    C: np.ndarray
    D_x: np.ndarray
    D_w: np.ndarray
    names: tuple[str, ...]
    differences: dict[str, FiniteDifference]
    fixed_point_error: tuple[float, float]


class ControllerModel:
    """A controller's sample about a state ``state0`` (its ``get_state()`` at convergence).

    Raises:
        LinearisationError: the controller has no ``get_state`` / ``set_state`` (its internal
            states cannot be read, so its sample cannot be linearised).
    """

    def __init__(self, controller, plant: PlantModel, state0: dict[str, np.ndarray]) -> None:
        name = getattr(controller, "name", type(controller).__name__)
        if not (callable(getattr(controller, "get_state", None))
                and callable(getattr(controller, "set_state", None))):  # fmt: skip
            raise LinearisationError(
                f"controller {name!r} has no linearisation: it does not expose its internal "
                "states (get_state / set_state), so its sample cannot be differentiated"
            )
        self.controller = controller
        self.plant = plant
        self.state0 = {k: np.array(v, copy=True) for k, v in state0.items()}
        self.period = 1.0 / float(controller.rate)
        frozen = FROZEN_FIELDS.get(name, ())
        self.fields: list[tuple[str, int]] = []  # (name, size) of the linearised fields
        for key, value in self.state0.items():
            if value.dtype != np.float64 or key in frozen:
                continue
            flag = self.state0.get(f"{key}_set")
            if flag is not None and not bool(flag):
                continue
            self.fields.append((key, value.size))
        self.names = tuple(f"{k}[{i}]" for k, n in self.fields for i in range(n))
        self.size = len(self.names)
        self._reference = ReferenceGenerator(plant.spec.platform, check_stroke=False)
        self._supply = plant.spec.hydraulics.supply_pressure
        self.scales = np.concatenate(
            [np.full(n, _FIELD_SCALES.get(k, 1e-3)) for k, n in self.fields]
        ) if self.fields else np.zeros(0)  # fmt: skip
        self.u0 = np.array(plant.equilibrium.hold_current, dtype=float)

    def _state(self, z: np.ndarray) -> dict[str, np.ndarray]:
        state = {k: np.array(v, copy=True) for k, v in self.state0.items()}
        i = 0
        for key, n in self.fields:
            state[key] = (state[key].reshape(-1) + z[i : i + n]).reshape(state[key].shape)
            i += n
        return state

    def _flat(self, state: dict[str, np.ndarray]) -> np.ndarray:
        parts = [
            np.asarray(state[k], dtype=float).reshape(-1) - self.state0[k].reshape(-1)
            for k, _ in self.fields
        ]
        return np.concatenate(parts) if parts else np.zeros(0)

    def sample(self, z: np.ndarray, x: np.ndarray, w: np.ndarray):
        """``(u, z_next)``: the command [mA] (absolute) and the next state's perturbation."""
        plant = self.plant
        pose, xi, hyd = plant.state_at(x)
        lengths, _, _ = plant.legs(pose, xi)
        h = plant.hydraulics
        pressures = np.stack([hyd[h.P1], hyd[h.P2]], axis=1)
        ship = plant.ship_at(w)
        measurement = Measurement(
            0.0, lengths, pressures, ship, self._supply, valve_currents=hyd[h.spool].copy()
        )
        self.controller.set_state(self._state(z))
        u = self.controller.step(measurement, self._reference(ship), self.period)
        return np.asarray(u, dtype=float), self._flat(self.controller.get_state())

    def linearise(self) -> ControllerLinearisation:
        """The Jacobians about (z, x, w) = 0."""
        nz = self.size
        z0, x0, w0 = np.zeros(nz), np.zeros(N_PLANT), np.zeros(18)
        u_ref, z_ref = self.sample(z0, x0, w0)

        def moved(size, j, h):
            e = np.zeros(size)
            e[j] = h
            return e

        def both(u, z):
            return np.concatenate([u, z])

        fz = jacobian(lambda j, h: both(*self.sample(moved(nz, j, h), x0, w0)), self.scales)
        fx = jacobian(lambda j, h: both(*self.sample(z0, moved(N_PLANT, j, h), w0)),
                      STATE_SCALES)  # fmt: skip
        fw = jacobian(lambda j, h: both(*self.sample(z0, x0, moved(18, j, h))), np.full(18, 1e-3))
        self.controller.set_state(self.state0)
        return ControllerLinearisation(
            A=fz.matrix[6:], B_x=fx.matrix[6:], B_w=fw.matrix[6:],
            C=fz.matrix[:6], D_x=fx.matrix[:6], D_w=fw.matrix[:6],
            names=self.names, differences={"z": fz, "x": fx, "w": fw},
            fixed_point_error=(float(np.abs(z_ref).max(initial=0.0)),
                               float(np.abs(u_ref - self.u0).max())),
        )  # fmt: skip
