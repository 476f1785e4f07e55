"""A light closed-loop harness for the controller tests (not a simulator).

Plant: the joint-space mechanical model ``M l_ddot + C l_dot + G + h = A1 x3`` with its terms
taken from a :class:`StewartDynamics` at the *reference* state of each controller sample (so the
plant equals the controller's nominal model when both carry the same payload), and the design
model's hydraulics ``x3_dot = g (K0 f u - A1 l_dot - C_lc x3)`` (+ an optional flow
disturbance), optionally with the cylinders' friction ``F_f = b l_dot + F_c tanh(l_dot / v_s)``
on the left of the mechanical equation (as in the full plant). Fixed-step RK4 at
``dt / substeps``; zero-order hold on the command; ideal sensors.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from stewart_pin.dynamics import StewartDynamics
from stewart_pin.hydraulics.design_model import DesignModel
from stewart_pin.reference import Measurement, ReferenceGenerator
from stewart_pin.states import ShipState, rotation_from_rpy


def roll_ship(t: float, amplitude: float, frequency: float) -> ShipState:
    """Ship rolling about its origin: roll = A sin(w t)."""
    w = 2.0 * np.pi * frequency
    angle = amplitude * np.sin(w * t)
    rate = amplitude * w * np.cos(w * t)
    acc = -amplitude * w * w * np.sin(w * t)
    return ShipState(
        pin.SE3(rotation_from_rpy(angle, 0.0, 0.0), np.zeros(3)),
        pin.Motion(np.zeros(3), np.array([rate, 0.0, 0.0])),
        pin.Motion(np.zeros(3), np.array([acc, 0.0, 0.0])),
    )


class LegSpacePlant:
    def __init__(
        self,
        dynamics: StewartDynamics,
        design: DesignModel,
        disturbance=None,
        friction=(0.0, 0.0, 0.005),
    ):
        self.dynamics = dynamics
        self.friction = friction  # (b [N s/m], F_c [N], v_s [m/s]), per leg
        self.design = design
        self.disturbance = disturbance  # flow [m^3/s] added to Q1, a function of t
        self.a1 = design.piston_area

    def freeze(self, reference, ship):
        p = reference.platform
        terms = self.dynamics.joint_space_terms(p.pose_platform_in_ship, p.twist, ship)
        self.mass = terms.mass
        self.mass_inv = np.linalg.inv(terms.mass)
        self.coriolis = terms.coriolis
        self.bias = terms.gravity + terms.coupling
        return terms

    def derivative(self, t, x, u):
        l_dot, x3 = x[6:12], x[12:18]
        b, fc, vs = self.friction
        force = self.a1 * x3 - self.coriolis @ l_dot - self.bias
        if b or fc:
            force = force - (b * l_dot + fc * np.tanh(l_dot / vs))
        l_ddot = self.mass_inv @ force
        x3_dot = self.design.pressure_rate(u, l_dot, x3)
        if self.disturbance is not None:
            x3_dot = x3_dot + self.design.gain * self.disturbance(t)
        return np.concatenate([l_dot, l_ddot, x3_dot])


def simulate(
    controller,
    plant: LegSpacePlant,
    duration: float,
    ship_fn=lambda t: ShipState(),
    dt: float = 1e-3,
    substeps: int = 10,
    length_offset=None,
    pressure_offset=None,
    record=("s", "e", "V_s", "payload_mass_hat", "x3_tilde", "theta_hat"),
):
    """Run the loop; returns a dict of recorded arrays (rows per controller sample)."""
    params = plant.dynamics.stewart.params
    refgen = ReferenceGenerator(params)
    ship = ship_fn(0.0)
    ref = refgen(ship)
    terms = plant.freeze(ref, ship)
    static = np.linalg.solve(
        np.eye(6),
        terms.mass @ ref.leg_accelerations
        + terms.coriolis @ ref.leg_rates
        + terms.gravity
        + terms.coupling,
    )
    x = np.concatenate([ref.leg_lengths, ref.leg_rates, static / plant.a1])
    if length_offset is not None:
        x[:6] += length_offset
    if pressure_offset is not None:
        x[12:] += pressure_offset
    n = int(round(duration / dt))
    h = dt / substeps
    out = {key: [] for key in record}
    out["t"], out["u"], out["error"] = [], [], []
    controller.reset(Measurement(0.0, x[:6].copy(), np.column_stack([x[12:], np.zeros(6)]), ship))
    t = 0.0
    for k in range(n):
        t = k * dt
        ship = ship_fn(t)
        ref = refgen(ship)
        plant.freeze(ref, ship)
        meas = Measurement(t, x[:6].copy(), np.column_stack([x[12:], np.zeros(6)]), ship)
        u = controller.step(meas, ref, dt)
        sig = controller.signals()
        out["t"].append(t)
        out["u"].append(u)
        out["error"].append(x[:6] - ref.leg_lengths)
        for key in record:
            if key in sig:
                out[key].append(np.array(sig[key]))
        for j in range(substeps):
            tj = t + j * h
            k1 = plant.derivative(tj, x, u)
            k2 = plant.derivative(tj + h / 2, x + h / 2 * k1, u)
            k3 = plant.derivative(tj + h / 2, x + h / 2 * k2, u)
            k4 = plant.derivative(tj + h, x + h * k3, u)
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return {key: np.array(value) for key, value in out.items() if len(value)}


def make_measurement(ship, reference, length_error, load_pressure, t=0.0):
    lengths = reference.leg_lengths + np.asarray(length_error, dtype=float)
    pressures = np.column_stack([np.asarray(load_pressure, dtype=float), np.zeros(6)])
    return Measurement(t, lengths, pressures, ship)
