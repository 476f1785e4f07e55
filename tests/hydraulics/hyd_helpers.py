"""Helpers of the hydraulics tests: each leg of the plant pushing its own mass."""

from __future__ import annotations

import numpy as np

from stewart_pin.hydraulics import HydraulicPlant


class LegsWithMasses:
    """``n`` plant legs, leg ``i`` pushing a point mass ``m`` along its axis against ``load``.

    State ``z = (plant state (4 n), x (n), v (n))``; ``m v' = F - load``. ``command(t)`` gives
    the valve currents [mA].
    """

    def __init__(self, plant: HydraulicPlant, mass, load, command):
        self.plant = plant
        self.n = plant.n_legs
        self.mass = np.broadcast_to(np.asarray(mass, dtype=float), (self.n,)).copy()
        self.load = np.broadcast_to(np.asarray(load, dtype=float), (self.n,)).copy()
        self.command = command
        self.last_force = np.zeros(self.n)

    def rhs(self, t: float, z: np.ndarray) -> np.ndarray:
        m = self.plant.n_state
        n = self.n
        x, v = z[m : m + n], z[m + n :]
        dstate, force = self.plant.derivative(z[:m], x, v, np.asarray(self.command(t), float))
        self.last_force = force
        return np.concatenate([dstate, v, (force - self.load) / self.mass])

    def state(self, plant_state, x, v) -> np.ndarray:
        n = self.n
        return np.concatenate(
            [plant_state, np.broadcast_to(x, (n,)), np.broadcast_to(v, (n,))]
        ).astype(float)

    def pressures(self, z: np.ndarray) -> np.ndarray:
        return z[: 2 * self.n]

    def position(self, z: np.ndarray) -> np.ndarray:
        m = self.plant.n_state
        return z[m : m + self.n]

    def velocity(self, z: np.ndarray) -> np.ndarray:
        m = self.plant.n_state
        return z[m + self.n :]


def rk4(
    system: LegsWithMasses, z0: np.ndarray, t_end: float, dt: float, clip: bool = True, record=None
):
    """Fixed-step RK4; after each step the plant state is clipped (the plant's contract).

    ``record(t, z_before_clip, z)`` is called after every step when given.
    Returns the final state.
    """
    z = np.array(z0, dtype=float)
    m = system.plant.n_state
    steps = int(round(t_end / dt))
    t = 0.0
    for _ in range(steps):
        k1 = system.rhs(t, z)
        k2 = system.rhs(t + dt / 2, z + dt / 2 * k1)
        k3 = system.rhs(t + dt / 2, z + dt / 2 * k2)
        k4 = system.rhs(t + dt, z + dt * k3)
        z_new = z + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        t += dt
        z_raw = z_new.copy() if record is not None else None
        if clip:
            system.plant.clip_state(z_new[:m], out=z_new[:m])
        if record is not None:
            record(t, z_raw, z_new)
        z = z_new
    return z


def numerical_jacobian(fun, z0: np.ndarray, scale: np.ndarray, rel: float = 1e-6) -> np.ndarray:
    """Central-difference Jacobian of ``fun`` at ``z0`` with steps ``rel * scale``."""
    n = z0.size
    jac = np.empty((n, n))
    for j in range(n):
        h = rel * scale[j]
        e = np.zeros(n)
        e[j] = h
        jac[:, j] = (fun(z0 + e) - fun(z0 - e)) / (2 * h)
    return jac
