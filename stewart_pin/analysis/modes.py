"""The closed loop's modes named in platform DOF, with frequencies and damping ratios.

A mode's eigenvector is measured in equivalent leg displacement [m] so that its parts compare:
the platform's pose (translation in m, rotation times the upper hinge radius r_A), each leg's
load pressure ``P1 - n P2`` through the hydraulic stiffness (``A1 dP_L / k_h``), each spool through
the leg speed it commands over one radian of the mode (``g ds / |s|``, ``g`` the valve's
no-load speed gain), and the controller's observer positions (m). The name is the platform DOF
carrying most of the pose part (a second DOF is added when it carries at least 30 % of the
first: ``"surge-pitch"``) when the pose part is the largest; otherwise ``"leg N hydraulic"``,
``"leg N spool"`` or ``"controller"``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .plant import P1, P2, POSE, SPOOL

__all__ = ["Mode", "modes", "least_damped", "DOF_NAMES"]

DOF_NAMES = ("surge", "sway", "heave", "roll", "pitch", "yaw")


@dataclass(frozen=True)
class Mode:
    """One closed-loop pole (of a conjugate pair, the one with positive frequency).

    Attributes:
        pole: s [1/s]. frequency: |s| / 2 pi [Hz]. damping: -Re(s) / |s|.
        name: See the module docstring.
        pose_share: Fraction of the mode's size in the platform's pose.
        dof_shares: (6,) the pose part per platform DOF (sums to 1).
    """

    pole: complex
    frequency: float
    damping: float
    name: str
    pose_share: float
    dof_shares: tuple[float, ...]


def modes(model) -> list[Mode]:
    """The modes of a :class:`~.closed_loop.ClosedLoopModel`, least damped first (real poles
    and conjugates counted once)."""
    values, vectors = np.linalg.eig(np.asarray(model.system.A))
    T = model.period
    spec = model.spec
    hyd = spec.hydraulics
    r_a = float(np.linalg.norm(spec.platform.geometry.platform_hinges_in_platform[0]))
    v1, v2 = hyd.chamber_volumes_at(hyd.reference_position)
    k_h = hyd.bulk_modulus * (hyd.piston_area**2 / v1 + hyd.annulus_area**2 / v2)
    n = hyd.area_ratio
    speed_gain = hyd.land_coefficient * np.sqrt(hyd.supply_pressure / 2.0) / hyd.piston_area
    names = model.state_names
    observer = [i for i, s in enumerate(names) if s.startswith("controller.observer_position")]
    out = []
    for value, vector in zip(values, vectors.T, strict=True):
        if value.imag < -1e-12 or abs(value) == 0.0:
            continue
        s = complex(np.log(complex(value)) / T)
        size = max(abs(s), 1e-9)
        pose = np.abs(vector[POSE]).astype(float)
        pose[3:] *= r_a
        load = np.abs(vector[P1] - n * vector[P2]) * hyd.piston_area / k_h
        spool = np.abs(vector[SPOOL]) * speed_gain / size
        ctrl = np.abs(vector[observer]) if observer else np.zeros(1)
        parts = {"pose": np.linalg.norm(pose), "load": load.max(), "spool": spool.max(),
                 "controller": ctrl.max()}  # fmt: skip
        total = sum(parts.values()) or 1.0
        largest = max(parts, key=parts.get)
        dof = pose / (pose.sum() or 1.0)
        if largest == "pose":
            order = np.argsort(-dof)
            name = DOF_NAMES[order[0]]
            if dof[order[1]] >= 0.3 * dof[order[0]]:
                name += "-" + DOF_NAMES[order[1]]
        elif largest == "load":
            name = f"leg {int(np.argmax(load)) + 1} hydraulic"
        elif largest == "spool":
            name = f"leg {int(np.argmax(spool)) + 1} spool"
        else:
            name = "controller"
        damping = -s.real / size if abs(s) > 1e-9 else 1.0
        out.append(Mode(s, abs(s) / (2 * np.pi), float(damping), name,
                        float(parts["pose"] / total), tuple(float(d) for d in dof)))  # fmt: skip
    out.sort(key=lambda m: m.damping)
    return out


def least_damped(model, min_frequency: float = 0.0) -> Mode:
    """The least-damped oscillatory mode above ``min_frequency`` [Hz]."""
    candidates = [m for m in modes(model) if m.pole.imag > 1e-9 and m.frequency >= min_frequency]
    return candidates[0]

