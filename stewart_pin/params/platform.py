"""Mechanical parameters of the platform: hinge geometry, payload, leg bodies and stroke.

Frames (see the README's conventions): the ship frame ``ship`` has x to the bow and z **down**
(normal to the deck), origin at the centre of the base hinge plane. The platform frame
``platform`` has its origin at the centre of the upper hinge plane, axes parallel to the ship's at
the neutral pose, which is ``pose_platform_in_ship = (R = I, t = (0, 0, -h))``.

Legs are numbered 0..5 in code (1..6 in the paper): leg 0 starts at the base hinge at
``-asin(d_B / 2 r_B)`` about the ship's z axis from x, then ``+asin(...)``, 120 deg minus, 120 deg
plus, and so on; each base hinge is joined to its nearest upper hinge.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ParameterError
from .base import Params, array_field, option, quantity

__all__ = [
    "GeometryParams",
    "PayloadParams",
    "LegParams",
    "PlatformParams",
    "circular_hinges",
]

PAPER_R_A = 1.01
PAPER_D_A = 0.15
PAPER_R_B = 1.43
PAPER_D_B = 0.2
PAPER_H = 1.203


def circular_hinges(
    radius_platform: float,
    chord_platform: float,
    radius_base: float,
    chord_base: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Hinge points of the paper's 6-6 layout, in their own plates' frames [m].

    Base pairs are centred at 0, 120, 240 deg, upper pairs at 60, 180, 300 deg, each hinge
    offset by ``asin(chord / (2 radius))`` along its circle; base hinge ``i`` joins the upper
    hinge nearest to it.

    Returns:
        ``(base_hinges_in_ship, platform_hinges_in_platform)``, each of shape (6, 3), z = 0.
    """
    for name, value in (
        ("radius_platform", radius_platform),
        ("chord_platform", chord_platform),
        ("radius_base", radius_base),
        ("chord_base", chord_base),
    ):
        if not (math.isfinite(value) and value > 0.0):
            raise ParameterError(f"must be a positive length in m, got {value}", name)
    if chord_base >= 2 * radius_base or chord_platform >= 2 * radius_platform:
        raise ParameterError("a hinge pair's chord must be shorter than its circle's diameter")
    half_base = math.asin(chord_base / (2.0 * radius_base))
    half_top = math.asin(chord_platform / (2.0 * radius_platform))
    base_angles, top_angles = [], []
    for k in range(3):
        centre = math.radians(120.0 * k)
        base_angles += [centre - half_base, centre + half_base]
    # base hinge centre-half joins the top pair centred 60 deg before, centre+half 60 deg after
    for k in range(3):
        centre = math.radians(120.0 * k)
        top_angles += [
            centre - math.radians(60.0) + half_top,
            centre + math.radians(60.0) - half_top,
        ]
    base = np.array(
        [[radius_base * math.cos(a), radius_base * math.sin(a), 0.0] for a in base_angles]
    )
    top = np.array(
        [[radius_platform * math.cos(a), radius_platform * math.sin(a), 0.0] for a in top_angles]
    )
    return base, top


_PAPER_BASE, _PAPER_TOP = circular_hinges(PAPER_R_A, PAPER_D_A, PAPER_R_B, PAPER_D_B)


@dataclass(frozen=True, eq=False)
class GeometryParams(Params):
    """The twelve hinge points and the neutral height of a 6-6 Stewart platform.

    A TOML table may give the hinge points directly, or the paper's circular layout as a
    sub-table ``circular = {radius_platform, chord_platform, radius_base, chord_base}`` [m].
    """

    base_hinges_in_ship: np.ndarray = array_field(
        _PAPER_BASE, shape=(6, 3), unit="m", doc="base (lower) hinge centres B_i in the ship frame"
    )
    platform_hinges_in_platform: np.ndarray = array_field(
        _PAPER_TOP, shape=(6, 3), unit="m", doc="upper hinge centres A_i in the platform frame"
    )
    neutral_height: float = quantity(
        PAPER_H,
        unit="m",
        doc="height h of the upper hinge plane above the base one at neutral",
        min=0.0,
        min_exclusive=True,
    )

    @classmethod
    def _preprocess(cls, data: dict[str, Any], prefix: str) -> dict[str, Any]:
        if "circular" in data:
            circ = data.pop("circular")
            if "base_hinges_in_ship" in data or "platform_hinges_in_platform" in data:
                raise ParameterError(
                    "give either 'circular' or the hinge points, not both",
                    f"{prefix}.circular" if prefix else "circular",
                )
            allowed = {"radius_platform", "chord_platform", "radius_base", "chord_base"}
            if not isinstance(circ, dict) or set(circ) != allowed:
                got = sorted(circ) if isinstance(circ, dict) else type(circ).__name__
                raise ParameterError(
                    f"expected exactly the keys {sorted(allowed)}, got {got}",
                    f"{prefix}.circular" if prefix else "circular",
                )
            from .units import convert_to_si

            values = {k: convert_to_si(v, "m", f"{prefix}.circular.{k}") for k, v in circ.items()}
            base, top = circular_hinges(**values)
            data["base_hinges_in_ship"] = base.tolist()
            data["platform_hinges_in_platform"] = top.tolist()
        return data

    def validate(self) -> None:
        base, top = self.base_hinges_in_ship, self.platform_hinges_in_platform
        for name, points in (("base_hinges_in_ship", base), ("platform_hinges_in_platform", top)):
            distances = np.linalg.norm(points[:, None, :] - points[None, :, :], axis=2)
            distances[np.diag_indices(6)] = np.inf
            if distances.min() < 1e-6:
                raise ParameterError("two hinge points coincide (degenerate platform)", name)
            centred = points - points.mean(axis=0)
            if np.linalg.matrix_rank(centred, tol=1e-6) < 2:
                raise ParameterError("the hinge points are collinear (degenerate platform)", name)
        # a degenerate (singular) neutral pose is checked with the kinematics
        from ..kinematics import leg_jacobian_at  # local import: kinematics imports params

        jac = leg_jacobian_at(self, np.eye(3), np.array([0.0, 0.0, -self.neutral_height]))
        cond = np.linalg.cond(jac)
        if not np.isfinite(cond) or cond > 1e6:
            raise ParameterError(
                f"the neutral pose is singular (cond(J) = {cond:.3g}); "
                "the hinges make a degenerate platform",
                "base_hinges_in_ship",
            )

    @classmethod
    def paper(cls) -> GeometryParams:
        """Table 1 of the paper: r_A 1.01, d_A 0.15, r_B 1.43, d_B 0.2, h 1.203 (all m)."""
        return cls()

    def neutral_leg_lengths(self) -> np.ndarray:
        """Hinge-to-hinge leg lengths at the neutral pose [m], shape (6,)."""
        top = self.platform_hinges_in_platform + np.array([0.0, 0.0, -self.neutral_height])
        return np.linalg.norm(top - self.base_hinges_in_ship, axis=1)


def _check_inertia(matrix: np.ndarray, field: str) -> None:
    if not np.allclose(matrix, matrix.T, atol=1e-9 * max(1.0, np.abs(matrix).max())):
        raise ParameterError("inertia matrix must be symmetric", field)
    eig = np.linalg.eigvalsh(matrix)
    if eig.min() <= 0.0:
        raise ParameterError(
            f"inertia matrix must be positive definite (eigenvalues {eig.round(6).tolist()})",
            field,
        )
    # triangle inequality of the principal moments
    if eig[0] + eig[1] < eig[2] * (1.0 - 1e-9):
        raise ParameterError(
            "principal moments violate the triangle inequality (not a physical body)", field
        )


@dataclass(frozen=True, eq=False)
class PayloadParams(Params):
    """The payload carried by the upper platform (plate included), in the platform frame."""

    mass: float = quantity(16000.0, unit="kg", doc="payload mass", min=0.0, min_exclusive=True)
    com_in_platform: np.ndarray = array_field(
        (0.0, 0.0, -0.35),
        shape=(3,),
        unit="m",
        doc="centre of mass in the platform frame (z down: -0.35 is 0.35 m above the hinges)",
    )
    inertia_about_com: np.ndarray = array_field(
        np.diag([2047.0, 2047.0, 954.2844]),
        shape=(3, 3),
        unit="kg m^2",
        doc="rotational inertia about the centre of mass, platform axes",
    )

    def validate(self) -> None:
        _check_inertia(self.inertia_about_com, "inertia_about_com")

    @classmethod
    def paper_nominal(cls) -> PayloadParams:
        """The 16 t payload of Table 1: what the controller's model believes."""
        return cls()

    @classmethod
    def paper_plant(cls) -> PayloadParams:
        """The 21 t payload the paper's simulations carry (inertia scaled with the mass)."""
        nominal = cls()
        scale = 21000.0 / nominal.mass
        return cls(
            mass=21000.0,
            com_in_platform=nominal.com_in_platform,
            inertia_about_com=nominal.inertia_about_com * scale,
        )


def _cylinder_inertia(mass: float, length: float, radius: float) -> np.ndarray:
    across = mass * (3.0 * radius**2 + length**2) / 12.0
    along = mass * radius**2 / 2.0
    return np.diag([across, across, along])


@dataclass(frozen=True, eq=False)
class LegParams(Params):
    """One leg's bodies and stroke (all six legs are alike). Axes: z along the leg, base to top."""

    barrel_mass: float = quantity(
        45.0, unit="kg", doc="barrel mass (with the base universal joint)", min=0.0
    )
    barrel_com_from_base: float = quantity(
        0.4,
        unit="m",
        doc="barrel centre of mass, distance from the base hinge along the leg",
        min=0.0,
    )
    barrel_inertia_about_com: np.ndarray = array_field(
        _cylinder_inertia(45.0, 0.8, 0.05),
        shape=(3, 3),
        unit="kg m^2",
        doc="barrel inertia about its centre of mass (across, across, along the leg)",
    )
    rod_mass: float = quantity(15.0, unit="kg", doc="rod mass (slides in the barrel)", min=0.0)
    rod_com_from_top: float = quantity(
        0.5,
        unit="m",
        doc="rod centre of mass, distance from the upper hinge along the leg",
        min=0.0,
    )
    rod_inertia_about_com: np.ndarray = array_field(
        _cylinder_inertia(15.0, 1.0, 0.0225),
        shape=(3, 3),
        unit="kg m^2",
        doc="rod inertia about its centre of mass (across, across, along the leg)",
    )
    length_min: float = quantity(
        1.35,
        unit="m",
        doc="shortest hinge-to-hinge leg length (end of stroke)",
        min=0.0,
        min_exclusive=True,
    )
    length_max: float = quantity(
        1.95,
        unit="m",
        doc="longest hinge-to-hinge leg length (end of stroke)",
        min=0.0,
        min_exclusive=True,
    )

    def validate(self) -> None:
        if self.length_max <= self.length_min:
            raise ParameterError(
                f"must exceed length_min = {self.length_min} m, got {self.length_max}", "length_max"
            )
        for mass_name, inertia_name in (
            ("barrel_mass", "barrel_inertia_about_com"),
            ("rod_mass", "rod_inertia_about_com"),
        ):
            inertia = getattr(self, inertia_name)
            if getattr(self, mass_name) == 0.0:
                if np.abs(inertia).max() > 0.0:
                    raise ParameterError("a massless body must have zero inertia", inertia_name)
            else:
                _check_inertia(inertia, inertia_name)

    def massless(self) -> LegParams:
        """The same legs without mass or inertia (for checks against a payload-only model)."""
        zero = np.zeros((3, 3))
        return self.replace(
            barrel_mass=0.0, barrel_inertia_about_com=zero, rod_mass=0.0, rod_inertia_about_com=zero
        )

    @property
    def stroke(self) -> float:
        """Usable stroke [m]."""
        return self.length_max - self.length_min


@dataclass(frozen=True, eq=False)
class PlatformParams(Params):
    """Everything mechanical about the platform: geometry, payload, legs and gravity."""

    geometry: GeometryParams = option(GeometryParams(), doc="hinge points and neutral height")
    payload: PayloadParams = option(PayloadParams(), doc="payload on the upper platform")
    legs: LegParams = option(LegParams(), doc="leg bodies and stroke")
    gravity: float = quantity(
        9.81,
        unit="m/s^2",
        doc="gravitational acceleration (along the inertial +z, which is down)",
        min=0.0,
    )

    def validate(self) -> None:
        lengths = self.geometry.neutral_leg_lengths()
        out = (lengths < self.legs.length_min) | (lengths > self.legs.length_max)
        if out.any():
            raise ParameterError(
                f"the neutral leg lengths {lengths.round(4).tolist()} m lie outside the stroke "
                f"[{self.legs.length_min}, {self.legs.length_max}] m",
                "legs.length_min",
            )

    @classmethod
    def paper(cls) -> PlatformParams:
        """Table 1 with the defaults of PARAMETERS.md (16 t nominal payload)."""
        return cls()

    def with_payload(self, payload: PayloadParams) -> PlatformParams:
        """The same platform carrying another payload."""
        return self.replace(payload=payload)
