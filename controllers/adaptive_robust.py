r"""The adaptive robust controller of section 3 (Eq. 15-33), with the signs derived again.

Notation and our sign convention
--------------------------------
States per leg (Eq. 9-11): ``x1 = l`` [m], ``x2 = l_dot`` [m/s], ``x3 = P_L = P1 - n P2`` [Pa].
The mechanical model of :mod:`stewart_pin.dynamics` is written with everything the actuators
must supply on the left:

    M l_ddot + C l_dot + G + h = A1 x3                                            (8, ours)

where ``G`` is the gravity force the legs carry (the paper's ``-G_l``) and ``h`` is the ship
coupling (the paper's ``+M_G q_ddot_b + C_G q_dot_b``). ``M_dot - 2 C`` is skew-symmetric.

Step 1: the mechanical subsystem (Eq. 15-24, re-derived)
--------------------------------------------------------
With ``e = x1 - l_d`` and ``z = int(e) dt``:

    s   = e_dot + lambda1 e + lambda2 z                                              (15)
    eta = lambda1 e + lambda2 z - l_dot_d          so   s = x2 + eta                 (16)

Write ``l_r_dot = -eta = l_dot_d - lambda1 e - lambda2 z`` (the "reference velocity") and
``l_r_ddot = l_ddot_d - lambda1 e_dot - lambda2 e``. Then ``s = x2 - l_r_dot`` and

    M s_dot = A1 x3 - C s - (M l_r_ddot + C l_r_dot + G + h)                        (20, ours)

With ``V_s = s^T M s / 2`` and the skew symmetry,
``dV_s/dt = s^T (A1 x3 - M l_r_ddot - C l_r_dot - G - h)``. Splitting ``x3 = x3d + x3~``, the
virtual control

    A1 x3d = M l_r_ddot + C l_r_dot + G + h - k1 s - k2 tanh(s / s_b)               (23, ours)

gives ``dV_s/dt = -s^T k1 s - s^T k2 tanh(s / s_b) + A1 s^T x3~`` (Eq. 24 with both sign
slips fixed: the printed Eq. 23 adds ``C s`` and flips the model term, Eq. 24 prints
``+k2 tanh``). In the paper's symbols this is
``A1 x3d = -(M eta_dot + C eta + G_paper - M_c qdd_b - C_c qd_b) - k1 s - k2 tanh(s)``.

*Mass-weighted feedback (default).* The leg-space mass matrix of this platform spans 365 kg
(the yaw mode) to 13.8 t: Table 2's diagonal ``k1 + k2 / s_b = 3e5 N s/m`` puts the light mode
at 820 rad/s, above the pressure loop, the spool and the sample rate (it goes unstable at
1 kHz). The default therefore weights the feedback by the mass matrix,
``-(M / m_bar)(k1 s + k2 tanh(s / s_b))`` with ``m_bar = tr M_l / 6`` at the neutral pose
(5.9 t, a constant), so every mode gets the rate ``(k1 + k2 / s_b) / m_bar ~ 51 1/s`` and the
gains keep Table 2's units and values on an average leg. Then
``dV_s/dt = -s^T (M / m_bar)(k1 s + k2 tanh(s / s_b)) + A1 s^T x3~``, negative definite in
``s`` for ``k1 > 0`` (the tanh part is ``>= 0`` in its linear region ``|s| < s_b``, always the
case with ``s_b = 1 m/s``). ``feedback_weighting = "identity"`` gives the printed law.

*Adaptive part.* The payload enters linearly: ``model terms = f_rest + Y theta`` with
``theta`` Pinocchio's 10 dynamic parameters of the payload about the platform origin
(:func:`~stewart_pin.dynamics.payload_parameters`). The controller's model (a
:class:`~stewart_pin.dynamics.StewartDynamics` on a model that believes 16 t, parameters
``theta_0``) gives ``f_nom``; the adapted model is

    f(theta_hat) = f_nom + Y (theta_hat - theta_0)

and with ``V = V_s + theta~^T Gamma^-1 theta~ / 2`` the update that cancels the ``s^T Y theta~``
cross term is

    theta_hat_dot = Proj( -Gamma Y^T s )

(a heavier payload than believed makes the legs sag: ``s < 0``, ``Y``'s mass column > 0, so the
mass estimate grows). ``Proj`` keeps ``theta_hat`` physically consistent (below).

*Desired compensation.* All model terms (``M, C, G, h, Y``) are evaluated at the **desired**
platform state (the reference's pose, twist and the acceleration that gives ``l_r_ddot``), the
ship state being the motion sensor's; it needs no forward kinematics, one set of Pinocchio
passes per step (:meth:`StewartDynamics.tree_terms`: CRBA, Coriolis matrix, RNEA; the law uses
``G + h`` only, which the coupling then carries), and the difference with the measured state is a
Lipschitz term in ``e`` that the feedback dominates (Yao's desired-compensation ARC). The
regressor ``Y`` is evaluated at the platform acceleration ``xi_r_dot = xi_dot_d +
J^-1 (l_r_ddot - l_ddot_d)`` so that it includes the payload's share of ``M l_r_ddot``; the
small ``C (l_r_dot - l_dot_d)`` correction keeps the nominal payload. ``Y`` is computed here from
Pinocchio's ``bodyRegressor`` of the platform body (twist and acceleration composed from the
ship's and the relative motion, gravity included), mapped to the legs with ``J^-T``: the same
as :meth:`StewartDynamics.payload_regressor` without a second tree pass (the tests check it).

Friction (not in the paper)
---------------------------
The cylinders' seals and guides (the plant's :class:`~stewart_pin.hydraulics.HydraulicParams`:
viscous ``b`` and Coulomb ``F_c tanh(v / v_s)``) take part of the actuator force. With the
friction force ``F_f`` opposing the leg velocity (``F_f,i > 0`` for ``l_dot_i > 0``), the
force balance ``A1 x3 = P1 A1 - P2 A2 = (force on the leg) + F_f`` gives

    M l_ddot + C l_dot + G + h + F_f(l_dot) = A1 x3,
    F_f,i = b_i l_dot_i + F_ci tanh(l_dot_i / v_s)                               (8f, ours)

so friction sits on the *left*, with the model terms, and is compensated with the same sign:
``A1 x3d = M l_r_ddot + C l_r_dot + G + h + F_f_hat - k1 s - k2 tanh(s / s_b)``. It enters
linearly in ``theta_f,i = (b_i, F_ci)`` through the per-leg regressor

    Y_f,i = (l_dot_d,i, tanh(l_dot_d,i / v_s)),     F_f_hat,i = Y_f,i theta_f_hat,i

With ``theta_f~ = theta_f_hat - theta_f`` and the true ``F_f = Y_f theta_f + d_f``,
``dV_s/dt`` gains ``s^T (F_f_hat - F_f) = s^T Y_f theta_f~ - s^T d_f``; adding
``theta_f~^T Gamma_f^-1 theta_f~ / 2`` to ``V``, the update that cancels the cross term is

    theta_f_hat_dot = Proj_[0, max]( -Gamma_f Y_f^T s )

(a leg extending, ``l_dot_d > 0``, lags when friction is under-estimated: ``s < 0``, so ``b``
and ``F_c`` grow.) ``Proj`` clips each coefficient to ``[0, viscous_max]``, ``[0, coulomb_max]``
(a box, so the clipped step keeps ``dV/dt <= 0``).

*Which velocity.* The regressor uses the **desired** rate ``l_dot_d`` for both columns (desired
compensation, as the model terms): it is noise-free and known ahead of the error, and the
mismatch ``d_f = F_f(l_dot) - F_f(l_dot_d)`` is Lipschitz in ``e_dot`` (slope ``b + F_c / v_s``,
at most ``2 F_c`` in size), left to the feedback like the other desired-compensation terms.
The reference velocity ``l_r_dot = l_dot_d - lambda1 e - lambda2 z`` (Slotine-Li) would turn
part of the viscous term into damping (``b l_dot = b l_r_dot + b s``), but it carries the
tracking error: during the start-up transient (the model believes 16 t, the legs sag by
tenths of a millimetre) ``-lambda1 e`` and ``s`` have a fixed sign and the viscous estimate
winds up. Measured on the full simulator (roll-sine 12 s): leg errors 0.013-0.035 mm with
``l_r_dot``, 0.0002-0.0006 mm with ``l_dot_d``. ``v_s`` is the controller's own (spec) value.

*Gain over the legs.* ``Gamma_f = Gamma (1 1^T + f I)`` per coefficient (``f =
individual_rate``), a positive semi-definite gain, so the Lyapunov argument above holds. The
six cylinders are alike, and the default ``f = 0`` adapts their common ``(b, F_c)`` (the
gradient ``sum_i Y_f,i s_i``). Per-leg freedom (``f > 0``) absorbs the payload's start-up
transient: while the payload estimate climbs from 16 t the sag pattern ``s`` is correlated
with some legs' ``l_dot_d`` for a fraction of a roll period, and those legs' coefficients run to
their bounds and come back over many periods (roll-sine 12 s: ``f = 0.1`` gives 0.01-0.08
mm, ``f = 1`` 0.05-0.07 mm, ``f = 0`` 0.0002-0.0006 mm). The common-mode sum cancels the
heave-like sag (opposite legs move opposite ways in roll) and converges in a few seconds.

*Defaults.* The nominal ``(b, F_c) = (1000 N s/m, 250 N)``, half of the plant's, are the
starting point; ``Gamma_b = 6e6 N s^2/m^3``, ``Gamma_c = 6e4 N/m`` (a few seconds to converge on
the roll, slower than the payload estimate so that the 5 t payload transient does not wind them
up; 3x faster makes the estimates oscillate in the heave case). ``compensation = false`` is the
paper's law. ``v_s`` defaults to the plant's 5 mm/s; the shape is not adapted, and a wrong
``v_s`` leaves a residual at every velocity reversal (roll-sine 12 s: leg errors 0.03-0.04 mm
at 10 mm/s, 0.04-0.07 mm at 2 mm/s, against 0.0002-0.0006 mm matched and 0.10-0.18 mm without
compensation).

Step 2: the hydraulic subsystem (Eq. 25-33, re-derived)
-------------------------------------------------------
Eq. (11): ``x3_dot = g (K0 f(x3) u - A1 x2 - C_lc x3) + g A`` with ``g = (1 + n^2) beta_e / V0``
and ``A`` the lumped disturbance in flow units [m^3/s] (the paper's ``A_u``). Then

    x3~_dot = g (F + A),      F = K0 f u - A1 x2 - C_lc x3 - x3d_dot / g   (known)   (25)

The control law (Eq. 26), a flow demand turned into a current through the valve model:

    q = A1 x2_hat + C_lc x3 + x3d_dot / g - rho1 phi(x3~) - (A_hat + beta(x3~))
    u = q / (K0 f(x3))            f on the branch of sign(q) (design model)          (26)

with ``phi(x) = gamma x + |x|^0.5 sign(x)``, ``beta = rho2 phi`` (so ``d beta / d x3~ =
rho2 phi'``, Eq. 33), gives ``x3~_dot = g (-rho1 phi - eps)`` with the I&I estimation error
``eps = A_hat + beta - A`` (Eq. 27; the printed Eq. 28 has ``+eps``). Immersion and invariance:

    A_hat_dot = -g rho2 phi'(x3~) (F + A_hat + beta)          (computable: F is known)
    =>  eps_dot = -g rho2 phi'(x3~) eps - A_dot                                       (34)

and while ``u`` is not saturated ``F + A_hat + beta = -rho1 phi``, i.e.
``A_hat_dot = g rho2 phi' rho1 phi`` (Eq. 31). ``F`` is taken with the *applied* (saturated)
current, so that saturation does not wind the estimate up. Discretisation: over one sample,
``phi'`` and ``F + beta`` are held and ``A_hat`` follows the linear ODE exactly,
``A_hat+ = -c + (A_hat + c) exp(-g rho2 phi' dt)`` with ``c = F + beta`` (stable for any gain);
``phi'(x) = gamma + 0.5 (|x| + delta)^-0.5`` is regularised by ``delta`` [Pa] at 0.
``A_hat`` is clamped at ``disturbance_limit``.

``x3d_dot`` comes from the command filter (:mod:`controllers.filters`, a second-order tracking
differentiator on ``x3d``); ``x2_hat`` from the leg-velocity observer. The term-by-term tests
in ``tests/controllers`` recompute every line above.

Physically consistent projection
--------------------------------
After each update ``theta_hat`` is mapped to ``(m, c, Sigma)``: mass, centre of mass
``c = h / m``, and the density-weighted second moment about the CoM
``Sigma = tr(I_c) / 2 * 1 - I_c`` (``I_c`` the inertia about the CoM). The payload is a physical
body iff ``m > 0`` and ``Sigma`` is positive semi-definite (Wensing et al. 2017; it implies a
positive inertia satisfying the triangle inequality). The projection clips ``m`` to
``[mass_min, mass_max]``, ``c`` to the box ``[com_min, com_max]`` and the eigenvalues of
``Sigma`` to ``[second_moment_min, second_moment_max]``, then maps back. (It is a projection in
these coordinates, not the Gamma-metric projection of the textbook proof.)

Gains, units and Table 2
------------------------
State units are SI (m, m/s, Pa, N, m^3/s), the current in mA.

* ``lambda1 = 20 1/s`` as Table 2.
* ``lambda2``: Table 2's ``8e-10`` (1/s^2) is homogeneous with ``lambda1`` in any length unit (s
  is linear in e), so no state scaling can make it matter: it is numerically zero (it looks
  like ``rho1``'s row copied). :meth:`ArcGains.paper` keeps it; the default ``lambda2 = 100
  1/s^2`` puts both roots of ``p^2 + lambda1 p + lambda2`` at 10 rad/s (critically damped
  surface, integral action against constant model errors).
* ``k1 = 2e5 N s/m`` (force per m/s of s) and ``k2 = 1e5 N`` as Table 2, with ``tanh(s / s_b)``
  and ``s_b = 1 m/s``, which is the paper's ``tanh(s)`` with s in m/s (so the k2 term is
  practically linear: ``k2 / s_b`` adds 1e5 N s/m of damping). ``k1 + k2 / s_b`` over a leg's
  effective mass (~5 t) gives a surface bandwidth near 60 rad/s.
* ``rho1`` [m^3/(s Pa)]: Eq. (26) is written in flows (``A1 x2``, ``C_lc x3``), so ``rho1 phi``
  is a flow and, with ``x3~`` in Pa and ``gamma = 1``, ``rho1`` is a pressure-to-flow gain like a
  leakage coefficient. Table 2's ``8e-10`` then makes the pressure loop ``g rho1 gamma ~ 700
  rad/s`` (``g = 8.8e11 Pa/m^3``): the scaling in which Table 2's number makes sense. That is
  above the 80 Hz (500 rad/s) spool and close to the 1 kHz sampling, so the default is
  ``rho1 = 3e-10`` (~260 rad/s); :meth:`ArcGains.paper` keeps ``8e-10``.
* ``gamma = 1 Pa^-0.5``: with x3~ in Pa, ``|x3~|^0.5`` dominates ``gamma x3~`` only below 1 Pa, so
  the finite-time term is a small boost near zero (a smaller gamma makes it matter).
* ``rho2`` (not in Table 2) [m^3/(s Pa)]: the I&I estimator's rate ``g rho2 gamma``; default
  ``1.5e-10`` (~130 rad/s).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from stewart_pin.compiled_entry import entry_point
from stewart_pin.dynamics import StewartDynamics, payload_parameters
from stewart_pin.errors import (
    ControllerError,
    NonFiniteError,
    SingularityError,
    UnreachablePoseError,
)
from stewart_pin.hydraulics.design_model import DesignModel
from stewart_pin.model import StewartModel
from stewart_pin.params import PlatformParams
from stewart_pin.params.base import Params, array_field, integer, option, quantity
from stewart_pin.reference import Measurement, Reference
from stewart_pin.states import ShipState

from . import _adaptive_robust_kernels as K
from ._adaptive_robust_kernels import (
    arc_step,
    arc_step_projected,
    body_regressor,
    model_terms_extrapolated,
    model_terms_knot,
    project_payload,
    ship_acceleration_coupling,
    task_regressor,
)
from .base import DEFAULT_RATE, BaseController, CompiledLaw, ControllerSpecError
from .filters import CommandFilterParams, VelocityObserverParams, tracker_gains
from .state import ControllerStateError, StateField

if TYPE_CHECKING:
    from .registry import ControllerContext

__all__ = [
    "ArcGains",
    "AdaptationParams",
    "FrictionParams",
    "ArcSpec",
    "AdaptiveRobustController",
    "payload_task_regressor",
    "project_payload_parameters",
    "build_adaptive_robust",
    # the compiled kernels (controllers._adaptive_robust_kernels)
    "body_regressor",
    "task_regressor",
    "project_payload",
    "ship_acceleration_coupling",
    "MODEL_TERMS_EVERY",
]


# ---------------------------------------------------------------------- parameters
MODEL_TERMS_EVERY = 5
_SAVED_SIZE = 6 * 5 + 3 + 10 + 12 + 12 + 2 * K.TERMS_SIZE + 2  # (ArcState.saved)
"""Default samples between evaluations of the model terms at the desired state (see
:class:`AdaptiveRobustController`; the bound of its effect: ``benchmarks/bench_accuracy.py``)."""


@dataclass(frozen=True, eq=False)
class ArcGains(Params):
    """Gains of the adaptive robust controller (see the module docstring for units)."""

    lambda1: float = quantity(20.0, unit="1/s", doc="sliding surface, error gain", min=0.0)
    lambda2: float = quantity(
        100.0, unit="1/s^2", doc="sliding surface, integral gain (Table 2: 8e-10)", min=0.0
    )
    k1: float = quantity(2e5, unit="N s/m", doc="linear sliding gain k1", min=0.0)
    k2: float = quantity(1e5, unit="N", doc="amplitude of the k2 tanh(s / s_b) term", min=0.0)
    sliding_boundary: float = quantity(
        1.0,
        unit="m/s",
        doc="s_b in tanh(s / s_b) (1 m/s: the paper's tanh(s))",
        min=0.0,
        min_exclusive=True,
    )
    rho1: float = quantity(
        3e-10, unit="m^3/(s Pa)", doc="pressure-error flow gain rho1 (Table 2: 8e-10)", min=0.0
    )
    rho2: float = quantity(
        1.5e-10, unit="m^3/(s Pa)", doc="I&I gain rho2, beta = rho2 phi", min=0.0
    )
    gamma: float = quantity(
        1.0,
        unit="Pa^-0.5",
        doc="gamma in phi(x) = gamma x + |x|^0.5 sign(x)",
        min=0.0,
        min_exclusive=True,
    )
    phi_regularisation: float = quantity(
        1.0,
        unit="Pa",
        doc="delta in phi'(x) = gamma + 0.5 (|x| + delta)^-0.5",
        min=0.0,
        min_exclusive=True,
    )
    feedback_weighting: str = option(
        "mass",
        doc="'mass': feedback -(M / m_bar)(k1 s + k2 tanh(s / s_b)); 'identity': "
        "-(k1 s + k2 tanh(s / s_b)) as printed",
        choices=("mass", "identity"),
    )
    integral_limit: float = quantity(
        0.05, unit="m s", doc="clamp of int(e) dt (anti-windup)", min=0.0, min_exclusive=True
    )
    disturbance_limit: float = quantity(
        5e-3, unit="m^3/s", doc="clamp of the I&I estimate A_hat", min=0.0, min_exclusive=True
    )

    @classmethod
    def paper(cls) -> ArcGains:
        """Table 2 read literally in SI state units (lambda2 = 8e-10, rho1 = 8e-10, identity
        feedback weighting as printed).

        On this platform at 1 kHz this reading is unstable (the 365 kg yaw mode gets 820 rad/s
        of feedback, see the module docstring); ``ArcGains.paper().replace(feedback_weighting=
        "mass")`` is the stable reading with Table 2's numbers.
        """
        return cls(lambda2=8e-10, rho1=8e-10, feedback_weighting="identity")


_NOMINAL_RATES = (2e4, 2e3, 2e3, 2e3, 2e2, 2e2, 2e2, 2e2, 2e2, 2e2)


@dataclass(frozen=True, eq=False)
class AdaptationParams(Params):
    """Adaptation of the payload's 10 inertial parameters, and the projection's bounds."""

    enabled: bool = option(True, doc="adapt the payload parameters", choices=(True, False))
    rates: np.ndarray = array_field(
        _NOMINAL_RATES,
        shape=(10,),
        unit="1",
        doc="Gamma (diagonal), per parameter (m, mc, I about the origin), SI: "
        "[theta_i] per (N/[theta_i] m/s) per s",
    )
    mass_min: float = quantity(
        1000.0, unit="kg", doc="lowest payload mass", min=0.0, min_exclusive=True
    )
    mass_max: float = quantity(
        60000.0, unit="kg", doc="highest payload mass", min=0.0, min_exclusive=True
    )
    com_min: np.ndarray = array_field(
        (-0.3, -0.3, -1.0), shape=(3,), unit="m", doc="lower corner of the CoM box (platform)"
    )
    com_max: np.ndarray = array_field(
        (0.3, 0.3, 0.0), shape=(3,), unit="m", doc="upper corner of the CoM box (platform)"
    )
    second_moment_min: float = quantity(
        1.0,
        unit="kg m^2",
        doc="lowest eigenvalue of Sigma = tr(I_c)/2 - I_c",
        min=0.0,
        min_exclusive=True,
    )
    second_moment_max: float = quantity(
        1e5, unit="kg m^2", doc="highest eigenvalue of Sigma", min=0.0, min_exclusive=True
    )

    def validate(self) -> None:
        from stewart_pin.errors import ParameterError

        if self.mass_max <= self.mass_min:
            raise ParameterError("must exceed mass_min", "mass_max")
        if np.any(self.com_max < self.com_min):
            raise ParameterError("must be >= com_min componentwise", "com_max")
        if self.second_moment_max <= self.second_moment_min:
            raise ParameterError("must exceed second_moment_min", "second_moment_max")
        if np.any(self.rates < 0.0):
            raise ParameterError("adaptation rates must be >= 0", "rates")


@dataclass(frozen=True, eq=False)
class FrictionParams(Params):
    """Adaptive compensation of the cylinders' friction (see "Friction" in the module docstring).

    The nominal coefficients are the adaptation's starting point, a designer's guess: by default
    half of :class:`~stewart_pin.hydraulics.params.HydraulicParams`' 2000 N s/m and 500 N, so
    that the estimate has to move.
    """

    compensation: bool = option(
        True,
        doc="compensate the friction in x3d (False: the paper's law, no friction term)",
        choices=(True, False),
    )
    adapt: bool = option(True, doc="adapt the coefficients (False: fixed at nominal)",
                         choices=(True, False))  # fmt: skip
    individual_rate: float = quantity(
        0.0,
        unit="1",
        doc="f in Gamma_f = Gamma (1 1^T + f I) over the legs: 0 adapts one common (b, F_c) "
        "offset, large f adapts each leg on its own",
        min=0.0,
    )
    viscous_regressor: str = option(
        "desired",
        doc="velocity of the viscous regressor: 'desired' l_dot_d or 'reference' l_r_dot",
        choices=("desired", "reference"),
    )
    viscous: float = quantity(
        1000.0, unit="N s/m", doc="nominal viscous coefficient b_i (every leg)", min=0.0
    )
    coulomb: float = quantity(
        250.0, unit="N", doc="nominal Coulomb force F_ci (every leg)", min=0.0
    )
    smoothing_velocity: float = quantity(
        0.005,
        unit="m/s",
        doc="v_s of the Coulomb regressor tanh(l_dot_d / v_s)",
        min=0.0,
        min_exclusive=True,
    )
    viscous_rate: float = quantity(
        6e6, unit="N s^2/m^3", doc="Gamma_b (common-mode gain on the viscous coefficients)", min=0.0
    )
    coulomb_rate: float = quantity(
        6e4, unit="N/m", doc="Gamma_c (common-mode gain on the Coulomb forces)", min=0.0
    )
    viscous_max: float = quantity(
        2e4, unit="N s/m", doc="upper bound of the b_i projection (lower: 0)", min=0.0,
        min_exclusive=True,
    )  # fmt: skip
    coulomb_max: float = quantity(
        5e3, unit="N", doc="upper bound of the F_ci projection (lower: 0)", min=0.0,
        min_exclusive=True,
    )  # fmt: skip

    def validate(self) -> None:
        from stewart_pin.errors import ParameterError

        if self.viscous > self.viscous_max:
            raise ParameterError("must be <= viscous_max", "viscous")
        if self.coulomb > self.coulomb_max:
            raise ParameterError("must be <= coulomb_max", "coulomb")


@dataclass(frozen=True, eq=False)
class ArcSpec(Params):
    """Spec of the adaptive robust controller: ``name = "adaptive-robust"``."""

    name: str = option("adaptive-robust", doc="controller name", choices=("adaptive-robust",))
    rate: float = quantity(DEFAULT_RATE, unit="Hz", doc="sample rate", min=0.0, min_exclusive=True)
    gains: ArcGains = option(ArcGains(), doc="control gains")
    adaptation: AdaptationParams = option(AdaptationParams(), doc="payload adaptation")
    friction: FrictionParams = option(FrictionParams(), doc="friction compensation")
    observer: VelocityObserverParams = option(VelocityObserverParams(), doc="leg-velocity observer")
    command_filter: CommandFilterParams = option(
        CommandFilterParams(), doc="tracking differentiator giving dx3d/dt"
    )
    model_terms_every: int = integer(
        MODEL_TERMS_EVERY,
        doc="samples between Pinocchio evaluations of the leg-space model terms at the desired "
        "state (M_l, C_l, J^-1, G_l + h_l); in between they are extrapolated linearly from "
        "the last two (1: every sample)",
        min=1,
        max=100,
    )


# ---------------------------------------------------------------------- pieces
def payload_task_regressor(
    pose_platform_in_ship: pin.SE3,
    twist: np.ndarray,
    acceleration: np.ndarray,
    ship: ShipState,
    gravity: np.ndarray,
) -> np.ndarray:
    """Task-space payload regressor W (6x10): the wrench (ship axes, about the platform origin)
    the legs must apply to carry a payload of dynamic parameters ``theta`` is ``W theta``.

    The platform's body twist and acceleration in the inertial frame are composed from the
    ship's body twist/acceleration and the relative motion (Featherstone's recursion for the
    platform free flyer), gravity entering as the base acceleration ``-g``; then Pinocchio's
    ``bodyRegressor`` and a rotation to ship axes. Leg space: ``Y = J^-T W``.

    Args:
        pose_platform_in_ship: X_sp.
        twist: (t_dot, omega) in ship axes.
        acceleration: (t_ddot, omega_dot) in ship axes.
        ship: ship state (body twist and its derivative).
        gravity: gravity acceleration in world axes (3,) (``model.gravity.linear``).
    """
    rot = pose_platform_in_ship.rotation
    rot_t = rot.T
    t_dot, omega = twist[:3], twist[3:]
    t_ddot, omega_dot = acceleration[:3], acceleration[3:]
    v_rel = pin.Motion(rot_t @ t_dot, rot_t @ omega)
    w0, w1, w2 = omega
    v0, v1, v2 = t_dot
    w_cross_v = np.array([w1 * v2 - w2 * v1, w2 * v0 - w0 * v2, w0 * v1 - w1 * v0])
    a_rel = pin.Motion(rot_t @ (t_ddot - w_cross_v), rot_t @ omega_dot)
    v_p = pose_platform_in_ship.actInv(ship.twist_ship_in_ship) + v_rel
    a_p = pose_platform_in_ship.actInv(ship.acceleration_ship_in_ship) + a_rel + v_p.cross(v_rel)
    rot_wp = ship.pose_ship_in_world.rotation @ rot
    a_gf = pin.Motion(a_p.linear - rot_wp.T @ gravity, a_p.angular)
    body = pin.bodyRegressor(v_p, a_gf)
    out = np.empty((6, 10))
    out[:3] = rot @ body[:3]
    out[3:] = rot @ body[3:]
    return out


def _inertia_from_theta(theta: np.ndarray) -> np.ndarray:
    ixx, ixy, iyy, ixz, iyz, izz = theta[4:10]
    return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])


def _pd_3x3(a: np.ndarray) -> bool:
    """Sylvester's criterion for a symmetric 3x3 (cheap, pure float arithmetic)."""
    (a00, a01, a02), (_, a11, a12), (_, _, a22) = a.tolist()
    m2 = a00 * a11 - a01 * a01
    det = (
        a00 * (a11 * a22 - a12 * a12)
        - a01 * (a01 * a22 - a12 * a02)
        + a02 * (a01 * a12 - a11 * a02)
    )
    return a00 > 0.0 and m2 > 0.0 and det > 0.0


def project_payload_parameters(
    theta: np.ndarray, bounds: AdaptationParams
) -> tuple[np.ndarray, bool]:
    """Project ``theta`` (Pinocchio's 10 parameters about the origin) onto consistent values.

    See "Physically consistent projection" in the module docstring. Returns (theta, active),
    ``active`` True when anything was clipped (``theta`` itself is returned when nothing is).
    """
    m_raw, hx, hy, hz, ixx, ixy, iyy, ixz, iyz, izz = theta.tolist()
    m = min(max(m_raw, bounds.mass_min), bounds.mass_max)
    m_conv = m_raw if m_raw > 0.0 else m
    cx, cy, cz = hx / m_conv, hy / m_conv, hz / m_conv
    # inertia about the CoM: I_c = I_o - (|h|^2 1 - h h^T) / m
    k = 1.0 / m_conv
    sxx = ixx - k * (hy * hy + hz * hz)
    syy = iyy - k * (hx * hx + hz * hz)
    szz = izz - k * (hx * hx + hy * hy)
    sxy, sxz, syz = ixy + k * hx * hy, ixz + k * hx * hz, iyz + k * hy * hz
    half_trace = 0.5 * (sxx + syy + szz)
    sigma = np.array(
        [
            [half_trace - sxx, -sxy, -sxz],
            [-sxy, half_trace - syy, -syz],
            [-sxz, -syz, half_trace - szz],
        ]
    )
    lo, hi = bounds.second_moment_min, bounds.second_moment_max
    c_raw = np.array([cx, cy, cz])
    c = np.minimum(np.maximum(c_raw, bounds.com_min), bounds.com_max)
    active = m != m_raw or bool((c != c_raw).any())
    eye = np.eye(3)
    if not (_pd_3x3(sigma - lo * eye) and _pd_3x3(hi * eye - sigma)):
        values, vectors = np.linalg.eigh(sigma)
        sigma = (vectors * np.clip(values, lo, hi)) @ vectors.T
        active = True
    if not active:
        return theta, False
    inertia_c = np.trace(sigma) * eye - sigma
    inertia_o = inertia_c + m * (float(c @ c) * eye - np.outer(c, c))
    out = np.empty(10)
    out[0] = m
    out[1:4] = m * c
    out[4:10] = (
        inertia_o[0, 0],
        inertia_o[0, 1],
        inertia_o[1, 1],
        inertia_o[0, 2],
        inertia_o[1, 2],
        inertia_o[2, 2],
    )
    return out, True


# ---------------------------------------------------------------------- controller
class AdaptiveRobustController(BaseController):
    """The adaptive robust controller (Eq. 15-33) with desired compensation.

    Args:
        model: the controller's nominal model: a :class:`StewartModel` or
            :class:`StewartDynamics` (default ``StewartModel(PlatformParams.paper())``, 16 t).
            Its payload is ``theta_0``, the adaptation's starting point.
        design: hydraulic design model (Eq. 7): ``K0, C_lc, V0, n, A1``, saturation.
        gains: :class:`ArcGains`.
        adaptation: :class:`AdaptationParams`.
        friction: :class:`FrictionParams` (adaptive friction compensation).
        observer: leg-velocity observer settings.
        command_filter: settings of the tracking differentiator for dx3d/dt.
        rate: sample rate [Hz].
        model_terms_every: samples between Pinocchio evaluations of the model terms at the
            desired state (default :data:`MODEL_TERMS_EVERY` = 5: every 5 ms at 1 kHz; 1:
            every sample). They are exogenous to the plant (the reference's pose and twist,
            the measured ship) and move at the sea's frequencies, so in between the leg-space
            terms ``M_l, C_l, J^-1, G_l`` and the coupling without the ship's acceleration are
            extrapolated linearly from the last two evaluations (the first sample after the
            first evaluation holds it), while the coupling with the ship's acceleration,
            ``K_l a_s`` (``h_l`` is linear in ``a_s``; :func:`ship_acceleration_coupling`),
            takes the sample's own measured acceleration: a noisy estimate extrapolated would
            move the results 200 times more. ``python benchmarks/bench_accuracy.py`` (12 s):
            the residual moves by at most 0.1 um and 12 udeg on roll-sine, 0.5 um on
            heave-sine and 0.04 um, 10 udeg on the MSS head sea with an MRU (halving the step:
            0.12 um and 35 udeg, 0.24 um, 0.07 um and 11 udeg); every 10 samples, 2-5x that.
            The knots are part of :meth:`get_state`.
    """

    name = "adaptive-robust"

    def __init__(
        self,
        model: StewartModel | StewartDynamics | None = None,
        design: DesignModel | None = None,
        gains: ArcGains | None = None,
        adaptation: AdaptationParams | None = None,
        observer: VelocityObserverParams | None = None,
        command_filter: CommandFilterParams | None = None,
        rate: float = DEFAULT_RATE,
        friction: FrictionParams | None = None,
        model_terms_every: int = MODEL_TERMS_EVERY,
    ) -> None:
        super().__init__(design=design, observer=observer, rate=rate)
        if (
            isinstance(model_terms_every, bool)
            or not isinstance(model_terms_every, (int, np.integer))
            or not 1 <= model_terms_every <= 100
        ):
            raise ControllerSpecError(
                f"must be a whole number of samples in [1, 100], got {model_terms_every!r}",
                "model_terms_every",
            )
        self.model_terms_every = int(model_terms_every)
        if model is None:
            model = StewartModel(PlatformParams.paper())
        if isinstance(model, StewartModel):
            model = StewartDynamics(model)
        if not isinstance(model, StewartDynamics):
            raise ControllerSpecError(
                f"expected a StewartModel or StewartDynamics, got {type(model).__name__}", "model"
            )
        self.dynamics = model
        self.gains = gains if gains is not None else ArcGains()
        self.adaptation = adaptation if adaptation is not None else AdaptationParams()
        self.friction = friction if friction is not None else FrictionParams()
        fr = self.friction
        self.friction_nominal = np.zeros((6, 2))
        if fr.compensation:
            self.friction_nominal[:, 0] = fr.viscous
            self.friction_nominal[:, 1] = fr.coulomb
        self.command_filter_params = (
            command_filter if command_filter is not None else CommandFilterParams()
        )
        self.theta_nominal = payload_parameters(model.stewart.params.payload)
        self._gravity = np.array(model.model.gravity.linear)
        d = self.design
        gn = self.gains
        b = self.adaptation
        neutral = model.joint_space_terms(model.stewart.neutral_pose(), np.zeros(6), ShipState())
        self.mean_leg_mass = float(np.trace(neutral.mass)) / 6.0
        # the constants of the compiled law (the K.G_* / K.U_* entries)
        law = np.zeros(K.LAW_GAINS)
        law[K.G_LAMBDA1], law[K.G_LAMBDA2], law[K.G_K1], law[K.G_K2] = (
            gn.lambda1, gn.lambda2, gn.k1, gn.k2
        )  # fmt: skip
        law[K.G_SB] = gn.sliding_boundary
        law[K.G_WEIGHTING] = 1.0 if gn.feedback_weighting == "mass" else 0.0
        law[K.G_MEAN_MASS] = self.mean_leg_mass
        law[K.G_INTEGRAL_LIMIT] = gn.integral_limit
        law[K.G_A1] = d.piston_area
        law[K.G_INV_VS] = 1.0 / fr.smoothing_velocity
        law[K.G_VISCOUS_REFERENCE] = 1.0 if fr.viscous_regressor == "reference" else 0.0
        law[K.G_RHO1], law[K.G_RHO2], law[K.G_GAMMA] = gn.rho1, gn.rho2, gn.gamma
        law[K.G_G], law[K.G_K0], law[K.G_CLC] = d.gain, d.flow_coefficient, d.leakage
        law[K.G_PS], law[K.G_PR] = d.supply_pressure, d.return_pressure
        law[K.G_N], law[K.G_FMIN] = d.area_ratio, d.min_flow_factor
        self._law = law
        upd = np.zeros(K.UPDATE_SETTINGS)
        upd[K.U_K0], upd[K.U_G], upd[K.U_RHO2] = d.flow_coefficient, d.gain, gn.rho2
        upd[K.U_GAMMA], upd[K.U_DELTA] = gn.gamma, gn.phi_regularisation
        upd[K.U_A_LIM] = gn.disturbance_limit
        upd[K.U_ADAPT_PAYLOAD] = 1.0 if b.enabled else 0.0
        upd[K.U_MASS_MIN], upd[K.U_MASS_MAX] = b.mass_min, b.mass_max
        upd[K.U_LO], upd[K.U_HI] = b.second_moment_min, b.second_moment_max
        upd[K.U_ADAPT_FRICTION] = 1.0 if (fr.compensation and fr.adapt) else 0.0
        upd[K.U_INDIVIDUAL] = fr.individual_rate
        upd[K.U_B_MAX], upd[K.U_C_MAX] = fr.viscous_max, fr.coulomb_max
        self._update_settings = upd
        self._rates = np.array(b.rates, dtype=float)
        self._friction_rates = np.array([fr.viscous_rate, fr.coulomb_rate])
        self._com_min = np.array(b.com_min, dtype=float)
        self._com_max = np.array(b.com_max, dtype=float)
        # work buffers of the compiled law (rows K.ROW_*), reused every step
        self._work = np.zeros((K.WORK_ROWS, 6))
        self._shown = np.zeros(K.SHOWN_SIZE)  # the estimates the last step's law used
        self._regressor = np.zeros((6, 10))
        self._filter_gains = np.zeros(3)  # alpha, beta / dt, started
        self._filter_dt = float("nan")
        # the model terms between their evaluations: the last two knots (TERMS_* layout) and
        # the leg-space buffers the law reads, extrapolated (model_terms_every > 1)
        self._knot_matrices, self._knot_vectors = np.zeros((5, 6, 6)), np.zeros((4, 6))
        self._ship_start = int(model.stewart.ship_v.start)  # (the ship's rows of the tree)
        if self._ship_start + 6 > int(model.blocks[:, 0].min()):
            raise ControllerSpecError("the ship joint's rows must come before the legs'", "model")
        self._reset_state()

    # ------------------------------------------------------------------ state
    def _reset_state(self) -> None:
        self.integral = np.zeros(6)
        self.theta_hat = self.theta_nominal.copy()
        self.friction_hat = self.friction_nominal.copy()  # (6, 2): b_i, F_ci
        self.disturbance_hat = np.zeros(6)  # A_hat [m^3/s]
        self._filter_state = np.zeros((2, 6))  # command filter: x3d estimate, dx3d/dt
        self._filter_gains[2] = 0.0
        self._v_s = 0.0
        self._projection_active = False
        self._stepped = False
        self._knots = np.zeros((2, K.TERMS_SIZE))  # the last and the previous knot
        self._knots_held = 0  # knots evaluated so far (0, 1, 2: enough to extrapolate)
        self._since_knot = 0  # samples since the last knot

    def _own_state_schema(self) -> dict[str, StateField]:
        six = StateField((6,))
        schema = {
            "integral": six,
            "theta_hat": StateField((10,)),
            "friction_hat": StateField((6, 2)),
            "disturbance_hat": six,
            "command_filter": StateField((2, 6)),
            "command_filter_started": StateField((), "bool"),
        }
        if self.model_terms_every > 1:  # (the knots of the model terms, and where they stand)
            schema["model_terms_knots"] = StateField((2, K.TERMS_SIZE))
            schema["model_terms_knots_held"] = StateField((), "int")
            schema["model_terms_since_knot"] = StateField((), "int")
        return schema

    def _get_own_state(self) -> dict[str, Any]:
        return {
            "integral": self.integral,
            "theta_hat": self.theta_hat,
            "friction_hat": self.friction_hat,
            "disturbance_hat": self.disturbance_hat,
            "command_filter": self._filter_state,
            "command_filter_started": self._filter_gains[2] > 0.5,
            **(
                {
                    "model_terms_knots": self._knots,
                    "model_terms_knots_held": self._knots_held,
                    "model_terms_since_knot": self._since_knot,
                }
                if self.model_terms_every > 1
                else {}
            ),
        }

    def _set_own_state(self, state: dict[str, np.ndarray]) -> None:
        self.integral = state["integral"]
        self.theta_hat = state["theta_hat"]
        self.friction_hat = state["friction_hat"]
        self.disturbance_hat = state["disturbance_hat"]
        self._filter_state = state["command_filter"]
        self._filter_gains[2] = 1.0 if bool(state["command_filter_started"]) else 0.0
        if self.model_terms_every > 1:
            self._knots = state["model_terms_knots"]
            self._knots_held = int(state["model_terms_knots_held"])
            self._since_knot = int(state["model_terms_since_knot"])
        self._v_s = 0.0
        self._projection_active = False
        self._stepped = False

    def _check_own_state(self, state: dict[str, np.ndarray]) -> None:
        if self.model_terms_every > 1:
            held, since = int(state["model_terms_knots_held"]), int(state["model_terms_since_knot"])
            if not 0 <= held <= 2:
                raise ControllerStateError(f"{held} is not 0, 1 or 2", "model_terms_knots_held")
            if not 0 <= since <= self.model_terms_every:
                raise ControllerStateError(
                    f"{since} is outside [0, {self.model_terms_every}]", "model_terms_since_knot"
                )

    def to_spec(self) -> dict[str, Any]:
        return ArcSpec(
            rate=self.rate,
            gains=self.gains,
            adaptation=self.adaptation,
            friction=self.friction,
            observer=self.observer_params,
            command_filter=self.command_filter_params,
            model_terms_every=self.model_terms_every,
        ).to_dict()

    @property
    def payload_mass_estimate(self) -> float:
        """The adapted payload mass [kg]."""
        return float(self.theta_hat[0])

    # ------------------------------------------------------------------ step
    def _command(
        self,
        measurement: Measurement,
        reference: Reference,
        dt: float,
        lengths: np.ndarray,
        velocity: np.ndarray,
        load_pressure: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        ship = measurement.ship
        rotation, translation, xi, acceleration_p = reference.platform.arrays()
        rotation_ship, _, twist_ship, acceleration_ship = ship.arrays()
        if dt != self._filter_dt:
            alpha, beta = tracker_gains(
                self.command_filter_params.bandwidth, self.command_filter_params.damping, dt
            )
            self._filter_gains[0], self._filter_gains[1] = alpha, beta / dt
            self._filter_dt = dt
        # -- the tree at the desired state (Pinocchio), then everything else in one compiled
        # call: the leg-space model terms, Eq. (15)-(26), friction, the command filter, the
        # saturation and the estimators (rows K.ROW_* of work); between the knots of the model
        # terms (model_terms_every > 1) the leg-space terms extrapolated instead of the tree
        u_sat = np.empty(6)
        # the law's arguments after the leg-space terms (the same on both paths below)
        law = (
            lengths, velocity, load_pressure, reference.leg_lengths, reference.leg_rates,
            reference.leg_accelerations, rotation, translation, xi, acceleration_p, twist_ship,
            acceleration_ship, rotation_ship, self._gravity, self.theta_hat, self.theta_nominal,
            self.friction_hat, self.integral, self.disturbance_hat, self._filter_state,
            self._filter_gains, dt, self._law, self._work, self._regressor, self.rated_current,
            u_sat, self._shown, self._rates, self._friction_rates, self._com_min, self._com_max,
            self._update_settings,
        )  # fmt: skip
        every = self.model_terms_every
        if every > 1 and self._knots_held and self._since_knot < every:
            fraction = self._since_knot / every if self._knots_held > 1 else 0.0
            matrices, vectors = self._knot_matrices, self._knot_vectors
            model_terms_extrapolated(self._knots, fraction, acceleration_ship, matrices, vectors)
            status, v_s, active = arc_step_projected(matrices, vectors, *law)
            self._since_knot += 1
        else:
            dynamics = self.dynamics
            # (the law needs G + h only: the coupling carries both, one Pinocchio pass fewer)
            mass, coriolis, gravity, with_ship = dynamics.tree_terms(
                rotation, translation, xi, pin.SE3ToXYZQUAT(ship.pose_ship_in_world), twist_ship,
                acceleration_ship, False,
            )  # fmt: skip
            tree = dynamics.tree
            matrices, vectors = dynamics.projection_buffers
            status, v_s, active = arc_step(
                tree.G, tree.G_dot, mass, coriolis, gravity, with_ship, tree.v_rel,
                tree.jacobian, tree.jacobian_dot, dynamics.blocks, matrices, vectors,
                *law,
            )  # fmt: skip
            if every > 1 and status != 1:
                model_terms_knot(
                    tree.G, mass, dynamics.blocks, self._ship_start, matrices, vectors,
                    acceleration_ship, self._knots,
                )  # fmt: skip
                self._knots_held = min(self._knots_held + 1, 2)
                self._since_knot = 1
        u = self._work[K.ROW_U].copy()
        if status == 1:
            raise SingularityError("the leg Jacobian is singular at the desired pose")
        if status == 2:
            raise ControllerError(f"{self.name}: the control law gave a non-finite command {u}")
        self._v_s, self._x3 = v_s, load_pressure
        self._projection_active = active
        self._stepped = True
        return u, u_sat

    # ------------------------------------------------------------------ compiled loop
    def compiled_law(self, dt: float) -> CompiledLaw | None:
        """The law for the simulator's compiled loop (:class:`~controllers.base.CompiledLaw`:
        :func:`~controllers._adaptive_robust_kernels.arc_interval`), from the second sample
        on (the observer and the command filter started at ``dt``); None before. A subclass
        or an instance that changes a method of the law (:data:`_LAW_METHODS`: :meth:`step`,
        :meth:`_command`, :meth:`_velocity`) is stepped from Python unless it offers its own
        ``compiled_law``."""
        if self._changes_law(AdaptiveRobustController, _LAW_METHODS):
            return None
        observer = self._compiled_observer()
        if observer is None or self._filter_gains[2] < 0.5 or dt != self._filter_dt:
            return None
        alpha, beta = tracker_gains(self.observer_params.bandwidth,
                                    self.observer_params.damping, dt)  # fmt: skip
        constants = K.ArcConstants(
            self._law, self._update_settings, self._rates, self._friction_rates, self._com_min,
            self._com_max, self._gravity, self.theta_nominal, np.zeros(6),
            self.model_terms_every, self._ship_start, self.rated_current, self._n, alpha,
            beta / dt, bool(self.observer_params.reference_feedforward),
        )  # fmt: skip
        counters = np.array([self._knots_held, self._since_knot], dtype=np.int64)
        self._counters = counters
        # (owned, C-ordered arrays: a restored state's are copies already)
        for name in ("integral", "theta_hat", "friction_hat", "disturbance_hat"):
            setattr(self, name, np.ascontiguousarray(getattr(self, name), dtype=float))
        self._filter_state = np.ascontiguousarray(self._filter_state, dtype=float)
        self._knots = np.ascontiguousarray(self._knots, dtype=float)
        position, rate, previous = observer
        state = K.ArcState(
            position, rate, previous, self._u, self.integral, self.theta_hat,
            self.friction_hat, self.disturbance_hat, self._filter_state, self._filter_gains,
            self._knots, counters, self._work, self._shown, self._regressor,
            self._knot_matrices, self._knot_vectors, np.zeros(6), np.zeros(6), np.zeros(6),
            np.full(2, np.nan), np.zeros(_SAVED_SIZE),
        )  # fmt: skip
        return CompiledLaw(K.arc_interval, constants, state, self._knots_ahead,
                           lambda: self._sync_compiled(state))  # fmt: skip

    def _knots_ahead(self, samples: np.ndarray, references: Any, measured: Any) -> K.ArcBlock:
        """The knots of the model terms that the block's controller ``samples`` (step
        indices) will use, computed ahead at their desired states (Pinocchio's passes, as
        :meth:`_command` makes them at its knots), on the knot schedule the samples follow
        from the present state (a sample that the compiled loop gives back computes its own)."""
        every = self.model_terms_every
        held, since = self._knots_held, self._since_knot
        knot_samples = []
        for j in samples.tolist():
            if every > 1 and held and since < every:
                since += 1
            else:
                knot_samples.append(j)
                held, since = min(held + 1, 2), 1
        count = len(measured.valid)
        knot_at = np.full(count, -1, dtype=np.int64)
        n = len(knot_samples)
        matrices, vectors = np.zeros((n, 5, 6, 6)), np.zeros((n, 4, 6))
        rows, ok = np.zeros((n, K.TERMS_SIZE)), np.zeros(n, dtype=bool)
        dynamics = self.dynamics
        tree, tree_terms, blocks = dynamics.tree, dynamics.tree_terms, dynamics.blocks
        valid, ship_start = measured.valid, self._ship_start
        rotations_ship, positions_ship = measured.rotation, measured.position
        twists_ship, accelerations_ship = measured.twist, measured.acceleration
        rotations, translations = references.rotations, references.translations
        twists = references.twists
        # the first knot through the dispatcher (it types the arguments), the others through
        # its entry point: every knot's arguments are of the same types (the same buffers,
        # rows of the same arrays)
        knot = K.model_terms_knot_ahead
        for k, j in enumerate(knot_samples):
            knot_at[j] = k
            if not valid[j]:
                continue
            acceleration_ship = accelerations_ship[j]
            try:
                mass, coriolis, gravity, with_ship = tree_terms(
                    rotations[j], translations[j], twists[j],
                    pin.SE3ToXYZQUAT(pin.SE3(rotations_ship[j], positions_ship[j])),
                    twists_ship[j], acceleration_ship, False,
                )  # fmt: skip
            except (UnreachablePoseError, NonFiniteError):
                # (a desired state later in the block the tree map refuses: that knot is not
                # ok, its sample is given back, and its own step raises the map's error at
                # its time, as one sample at a time)
                continue
            ok[k] = knot(
                tree.G, tree.G_dot, mass, coriolis, gravity, with_ship, tree.v_rel,
                tree.jacobian, tree.jacobian_dot, blocks, ship_start, acceleration_ship,
                matrices[k], vectors[k], rows[k],
            )  # fmt: skip
            if knot is K.model_terms_knot_ahead:
                knot = entry_point(knot)
        return K.ArcBlock(knot_at, matrices, vectors, rows, ok)

    def _sync_compiled(self, state: K.ArcState) -> None:
        """:class:`~controllers.base.CompiledLaw`'s sync: the knot counters and the last
        compiled sample's signals back into the controller."""
        self._knots_held, self._since_knot = int(state.counters[0]), int(state.counters[1])
        if state.last[0] != state.last[0]:  # (NaN: no compiled sample since the last sync)
            return
        self._v_s, self._x3 = float(state.last[0]), state.x3.copy()
        self._projection_active = bool(state.last[1] > 0.5)
        self._stepped = True
        self._signals["u"] = state.u_sat.copy()
        self._signals["u_unsaturated"] = self._work[K.ROW_U].copy()
        self._signals["velocity_estimate"] = state.velocity.copy()
        state.last[0] = np.nan

    def signals(self) -> dict[str, np.ndarray]:
        """Internal signals of the last step (new arrays, built on demand)."""
        out = dict(self._signals)
        if not self._stepped:
            return out
        w = self._work
        shown = self._shown
        a_hat = shown[K.SHOWN_A_HAT : K.SHOWN_A_HAT + 6].copy()
        theta = shown[K.SHOWN_THETA : K.SHOWN_THETA + 10].copy()
        friction = shown[K.SHOWN_FRICTION : K.SHOWN_FRICTION + 12].reshape(6, 2).copy()
        beta = w[K.ROW_BETA].copy()
        out.update(
            {
                "e": w[K.ROW_E].copy(),
                "e_dot": w[K.ROW_E_DOT].copy(),
                "integral": self.integral.copy(),
                "s": w[K.ROW_S].copy(),
                "V_s": np.array([self._v_s]),
                "x3d": w[K.ROW_X3D].copy(),
                "x3d_dot": w[K.ROW_X3D_DOT].copy(),
                "x3": np.array(self._x3, dtype=float),
                "x3_tilde": w[K.ROW_X3T].copy(),
                "f_model": w[K.ROW_F_MODEL].copy(),
                "f_robust": w[K.ROW_F_ROBUST].copy(),
                "f_friction": w[K.ROW_F_FRICTION].copy(),
                "friction_hat": friction,
                "A_u_hat": a_hat,
                "beta": beta,
                "disturbance_estimate": a_hat + beta,
                "theta_hat": theta,
                "payload_mass_hat": np.array([theta[0]]),
                "projection_active": np.array([float(self._projection_active)]),
            }
        )
        return out


_LAW_METHODS = ("step", "_command", "_velocity")
"""The methods whose arithmetic :func:`~controllers._adaptive_robust_kernels.arc_interval`
copies."""


def build_adaptive_robust(spec: ArcSpec, context: ControllerContext) -> AdaptiveRobustController:
    """The registered factory of ``"adaptive-robust"``."""
    return AdaptiveRobustController(
        context.model,
        context.design,
        gains=spec.gains,
        adaptation=spec.adaptation,
        friction=spec.friction,
        observer=spec.observer,
        command_filter=spec.command_filter,
        rate=spec.rate,
        model_terms_every=spec.model_terms_every,
    )
