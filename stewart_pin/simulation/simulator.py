"""The closed loop: ship motion -> sensor -> reference -> controller (sampled, ZOH) -> valves ->
hydraulic plant -> actuator forces -> closed-chain dynamics on the moving ship -> new state.

State integrated: the platform's pose relative to the ship (``pin.SE3``), its twist ``xi``
(ship axes) and the hydraulic state of the six legs (pressures, spools). The tree's
configuration is rebuilt from the pose at every evaluation, so the six loops stay closed to
rounding (the loop residual Pinocchio computes is recorded; it stays near 1e-15 m).

Integrator: classical RK4 with a fixed step (default 1 ms, the controller's period). The pose
moves with the stage twists through the exponential map in ship axes; the rotations per step are
about 1e-4 rad, so the Lie-group commutator corrections are far below what is measured. The
actuator forces, the leg lengths and rates and the hydraulics are evaluated at every stage.

The configuration-dependent mechanism terms (``M_p^-1`` and the bias ``b_p`` of
:meth:`StewartDynamics.mass_and_bias`: Coriolis, gravity, ship coupling; one CRBA and one RNEA)
vary with the ship's motion and the platform's pose, slowly against the hydraulics: they are
evaluated every ``spec.mechanism_steps`` steps (default 2: every 2 ms) and extrapolated linearly
in between and to the RK4 stages, with their rates from the previous evaluation (second order
in these terms; :func:`~stewart_pin.simulation._step.plant_step`). The tree map that checks the
universal joints' range and the legs' conditioning runs with them, so an unreachable pose is
reported at most ``mechanism_steps - 1`` steps late; the state check (non-finite values, a
runaway twist, the platform far from neutral) runs at every step.

Measured with ``python benchmarks/bench_accuracy.py`` on 12 s of roll and heave with PID and the
adaptive robust controller (residuals of 0.1 um to 50 mm); ``tests/simulation/test_simulator.py``
bounds both at 1 um on 3 s of roll with PID, and checks the second order:

* halving the step from 1 ms to 0.5 ms changes the residual series by at most 0.3 um in roll
  and 1.4 um in heave (0.2 um with the adaptive controller);
* the mechanism terms every 2 ms instead of every 1 ms step change them by at most 0.4 um in
  roll and 1.4 um in heave (0.13 um): as much as halving the step; every 4 ms by 2.5-5x that
  (second order).

So the adaptive robust controller's sub-micron residuals (ideal sensors) sit at the level of
the integration error, and their digits below 0.1 um are not meaningful.

The controller runs at its own rate with a zero-order hold; it sees only what a real one sees
(:class:`~stewart_pin.reference.Measurement`). What is exogenous to the plant is computed a
block ahead (``Simulator(..., block_ahead=True)``, the default): with a perfect sensor, the
references of each block of true ship states
(:meth:`~stewart_pin.reference.ReferenceGenerator.block`; a sample a sensor fault acts on is
marked not valid and left to its own call); with a real sensor, its readings (through the
sensor faults, in order, as one sample at a time: :meth:`_faulty_readings`), the estimator's
estimates of the block's controller samples and their references, so the estimator sees the
same readings, stamps and flags at the same times and its state and the faults' memory at a
block boundary, where checkpoints are written, are the same (to rounding: below); a sample a
sensor fault acts on is marked not valid, and the supervisor's plan makes its full checks of
it (not its one-check path) with its estimate computed ahead; the sample on which it would
report goes through the general composition. A sample
on which the supervisor has nothing to do goes through its one-check path
(:meth:`.Supervisor.quiet_sample`, which also refuses a stale stamp and takes a reading
repeated between a slower sensor's samples, not yet frozen); while it acts, in the compiled
loop, through its plan (below). Tests run each case with ``block_ahead`` and without (one
sample at a time through the general composition) and find the series and events equal, bit for
bit on the ideal, supervisor-reduced and perfect-sensor-fault cases; with the estimator computed
ahead (sensor, sensor and supervisor-reduced, a valve fault, each sensor fault) its block is
the compiled twin of its per-sample ``reading`` (the same steps in another summation order:
estimates within 1e-15 relative), and the series agree to 1e-7 of their size, the events
exactly.

The compiled loop (README, "The compiled loop"): with a controller that offers a compiled law
(:meth:`controllers.base.BaseController.compiled_law`) and the references ahead, the steps
between two of the plant's Pinocchio passes run in one compiled call (:meth:`_block_compiled`:
the measurement, the supervisor's quiet checks, the law, the command faults, the guard, the
valve faults, the RK4 step with the step's supply pressure, the output rows); a sample it
gives back goes through :meth:`_general_step`, the one-step-at-a-time composition. The
supervisor that acts (reduced, hold, park, a blend, the sensor unhealthy or a sensor fault's
reading ahead) runs from a plan (:mod:`._supervisor_plan`, :meth:`_supervisor_plan`): its
reading checks, supply check and composed references computed ahead on a copy of it, the
law's terms ahead at those references (a block input set per plan), its plant-dependent checks
(pressure and tracking timers, load filter, guard) in the compiled samples, a sample it
reports on given back, its state after the last sample taken back from the plan. With faults
(:mod:`.faults.compiled`): the command and valve faults run as their compiled twins from small
tables, a pump trip's supply pressure is computed per step ahead, a sensor fault's readings
with the block's (above); a sample a sensor fault acts on, a load shift's step (the model is
rebuilt) go through the general composition (no compiled set is built for a step whose
sample is not valid ahead: :meth:`_invalid_sample_from`); a controller sample that logs a
fault's injection or clearance ends a compiled call, whose events are logged after it (so
they keep their order). Without a supervisor the compiled samples skip its checks. Not in it:
the legs locked, a fault type without a compiled twin (a plugin's), a plugin sensor fault
whose reading is not a ship state (the block's readings are then not computed ahead), a
perfect sensor's samples a sensor fault acts on, the samples the supervisor reports on.
``tests/simulation/test_compiled_loop.py``, ``test_compiled_sensor_faults.py`` and
``test_compiled_supervisor.py`` check it against ``block_ahead=False``.

One controller sample, with faults (:mod:`.faults`) and the supervisor (:mod:`.supervisor`):
sensor reading (sensor faults) -> supervisor's sensor check -> measurement -> reference (Eq. 14)
-> supervisor's reference -> controller -> command faults -> supervisor's command guard ->
valve faults -> plant (with the supply pressure of a pump trip, per step). The supervisor is
built from ``spec.supervisor`` (enabled by default) and the faults from ``spec.faults``; in
normal mode the supervisor passes the reference and the command through untouched, so a
fault-free run is the same with it or without it.

Long runs: with a directory, ``keep_series=False`` keeps no series in memory (the metrics are
read back from the file in blocks), and ``spec.checkpoint_interval`` sets how often a
checkpoint is written (:mod:`.checkpoint`); :meth:`Simulator.resume` continues from it.

Integrity (:mod:`.lock`, :mod:`.interrupts`, :mod:`.results`): a run takes its directory's
lock before it writes anything (a second writer gets :class:`~.lock.ResultsLockedError`);
SIGINT and SIGTERM stop the loop at the next block boundary, where a checkpoint is written and
the run is closed ``partial`` before :class:`~.interrupts.RunInterrupted` is raised; a write
error ends the run with :class:`~.results.ResultsWriteError` (the status marked partial where
the disk allows); the closing writes a last checkpoint first (unless
``checkpoint_interval = 0``: then none is ever written), so a kill while closing leaves a
directory that resumes; any other failure while closing marks the run partial. A Simulator
runs once (a second :meth:`Simulator.run` is refused: it would start from the first's end).
"""

from __future__ import annotations

import contextlib
import inspect
import math
import time as wallclock
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
import pinocchio as pin

from .._kinematics_kernels import legs_kernel
from ..compiled_entry import entry_point as _entry_point
from ..dynamics import StewartDynamics
from ..errors import (
    DynamicsError,
    EstimatorError,
    NonFiniteError,
    ResultsError,
    SimulationDivergedError,
    SimulationError,
    StewartPinError,
)
from ..estimation import EstimatedReading, estimator_from_spec
from ..hydraulics import HydraulicPlant
from ..model import StewartModel
from ..packed import copy_back
from ..params import PayloadParams
from ..reference import Measurement, Reference, ReferenceBlock, ReferenceGenerator
from ..ship import motion_from_spec, sensor_from_spec
from ..small_linalg import quaternions_xyzw
from ..states import ShipSamples, ShipState
from ._step import (
    HYD_SUPPLY,
    MECH_SIZE,
    MECH_VALID,
    ROW_CONFIDENCE,
    ROW_LOOP_RESIDUAL,
    ROW_MODE,
    ROW_POSE_ROTATION,
    ROW_POSE_TRANSLATION,
    ROW_TIME,
    ROW_WIDTH,
    SAMPLE_CURRENTS,
    SAMPLE_LEGS_DESIRED,
    SAMPLE_POSE_IN_SHIP,
    SAMPLE_PRESSURES,
    SAMPLE_RESIDUAL,
    SAMPLE_SHIP_AT_PLATFORM,
    SPLIT_SENSING,
    SPLIT_SHIP_USED,
    SPLIT_TRACKING,
    BlockSteps,
    GivenBuffers,
    LoopStatus,
    MeasuredShip,
    PlantBuffers,
    PlantConstants,
    ReferenceArrays,
    ShipBlock,
    StepStatus,
    finite_vector,
    measurement_arrays,
    pack_loop_set,
    plant_step,
    sample_row,
    split_row,
    state_check,
)
from ._supervisor_kernels import Q_LAST_SAMPLE, Q_SIZE, Q_TAKEN, SupervisorQuiet
from ._supervisor_plan import SupervisorPlan, plan_samples
from .checkpoint import (
    CHECKPOINT,
    CheckpointError,
    CheckpointLayout,
    read_checkpoint,
    validate_checkpoint,
    write_checkpoint,
)
from .faults import FaultInjector, SensorReading
from .faults.compiled import FaultTables
from .interrupts import DeferredInterrupts, RunInterrupted
from .lock import DirectoryLock
from .metrics import Metrics, compute_metrics
from .plausibility import check_sea
from .results import (
    SERIES,
    ResultsWriteError,
    ResultsWriter,
    check_series_for_resume,
    ensure_space,
    read_status,
    write_error,
)
from .spec import RunSpec
from .supervisor import supervisor_from_spec

if TYPE_CHECKING:  # the one controller interface; the loop needs nothing else of controllers
    from controllers.base import Controller

_ZERO6 = np.zeros(6)

__all__ = ["Simulator", "SimulationResult", "ValvesClosed"]

_FLOAT = np.dtype(float)

_TWIST_BOUND = 20.0
"""Divergence bound on every entry of the platform twist [m/s, rad/s]."""
_OFFSET_BOUND = 1.0
"""Divergence bound on the platform's distance from neutral, per axis [m]."""

_BLOCK = 2000
"""Integration steps per block (ship motion sampled per block; checkpoints at block starts)."""

_PLAN_LEAST, _PLAN_MOST = 32, 4096
"""The controller samples of the supervisor's first plan after one cut short, and of the
longest (:mod:`._supervisor_plan`; each plan taken whole doubles the next)."""


def _row_columns() -> dict[str, int]:
    """The first column of each series in the compiled loop's output rows (``ROW_*``)."""
    columns, at = {}, 0
    for name, (width, _, _) in SERIES.items():
        columns[name] = at
        at += max(width, 1)
    return columns


_ROW_COLUMNS = _row_columns()


class _CompiledSet(NamedTuple):
    """One set of the compiled loop's bundles (:meth:`Simulator._compiled_bundles`)."""

    law: Any  # the controller's CompiledLaw
    arguments: tuple  # the interval kernel's packed sets (the block's, the call's), the tree
    inputs: tuple  # the block's packed set and its view of the output rows
    plant_originals: PlantBuffers  # the arrays the plant's bundle was packed from
    plant: PlantBuffers  # views into the packed arrays (what the compiled calls update)
    given: GivenBuffers
    supervisor_originals: Any  # the supervisor's SupervisorQuiet
    supervisor: Any  # its views
    state: Any  # the views of the law's state
    faults: FaultTables  # the views of the fault tables (the stuck spools' memory)
    plan: SupervisorPlan | None  # the supervisor's plan (None: its quiet checks, or none)


# the plant bundle's arrays that the simulator writes before a compiled call (the Pinocchio
# pass's), not copied back
_PLANT_INPUTS = ("hyd_constants", "g_map", "mass", "bias")


class LoopState(NamedTuple):
    """The integrated state between steps, and the command the controller sent last."""

    pose: pin.SE3  # the platform in the ship
    xi: np.ndarray  # its twist (ship axes) [m/s, rad/s]
    hyd: np.ndarray  # the hydraulic state: P1, P2 [Pa], spool, spool rate
    u: np.ndarray  # the controller's last command [mA]


class GivenReference(NamedTuple):
    """What the residual split of an output sample needs of the last controller sample (the
    reference it got and the ship state that reference was built from; carried between blocks
    and in the checkpoint)."""

    rotation_platform_to_ship: np.ndarray  # the reference's platform pose in the ship
    translation_platform_in_ship: np.ndarray  # [m]
    leg_lengths: np.ndarray  # the reference's leg lengths [m]
    rotation_ship_to_world: np.ndarray  # the (measured) ship pose it was built from
    translation_ship_in_world: np.ndarray  # [m]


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

    def get_state(self) -> dict[str, np.ndarray]:
        return {}

    def set_state(self, state: dict[str, np.ndarray]) -> None:
        if state:
            raise SimulationError(f"ValvesClosed has no state, got the fields {sorted(state)}")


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
        wall_time: Wall-clock seconds spent integrating (all sessions of a resumed run).
        directory: The results directory, or None.
        simulated_time: Time of the last sample [s].
        stale_lock: When the run took over a stale lock of its directory, whose (else None).
    """

    spec: RunSpec
    series: dict[str, np.ndarray]
    metrics: Metrics
    status: str
    reason: str
    events: list[dict[str, Any]]
    wall_time: float
    directory: Path | None
    simulated_time: float = math.nan
    stale_lock: str | None = None

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall-clock second."""
        end = self.simulated_time
        if not math.isfinite(end):
            end = float(self.series["time"][-1])
        return end / self.wall_time if self.wall_time > 0 else math.inf


class Simulator:
    """One closed-loop run of the platform on a moving ship.

    Args:
        spec: The run's input.
        controller: The controller (a :class:`controllers.base.Controller`); the composition
            root (:mod:`stewart_pin.runner`) builds it from ``spec.controller``.
        supervisor: The supervisor (see :mod:`stewart_pin.simulation.supervisor`); None builds
            it from ``spec.supervisor`` (enabled unless ``enabled = false``); False: none.
        faults: A :class:`~stewart_pin.simulation.faults.FaultInjector`; None builds it from
            ``spec.faults``; False: none.
        lock_legs: Hold every leg at its initial length, rigidly (a kinematic lock: the
            platform then moves exactly with the ship; the hydraulics are not integrated).
        block_ahead: Compute what is exogenous to the plant a block ahead (the sensor's
            readings, the estimator's estimates and their references, for the controller
            samples of each block of ``2000`` steps) and let a sample on which the supervisor
            has nothing to do through its one-check path (:meth:`.Supervisor.quiet_sample`);
            with a compiled law, the compiled loop, the supervisor that acts from its plan.
            False: one sample at a time through the general composition (the reference the
            tests compare the fast path against; the results are the same, bit for bit).
        blas_threads: The threads the BLAS and OpenMP pools (NumPy's OpenBLAS, MKL) may use
            while :meth:`run` runs (``threadpoolctl``; restored after): 1 by default. The
            loop's matrix products are small (a ship block's harmonics, 5x5 filter matrices),
            where a second BLAS thread only adds its hand-over: on a 2-core machine with other
            work, a head-sea run took 1.6x longer with OpenBLAS's 2 threads than with 1
            (``benchmarks/bench_simulation.py``); and a campaign runs one process per core
            already. The results do not depend on it (each product's sums keep their order).
            None: the pools as they are.
    """

    def __init__(
        self,
        spec: RunSpec,
        controller: Controller,
        supervisor: Any | None = None,
        faults: Any | None = None,
        lock_legs: bool = False,
        block_ahead: bool = True,
        blas_threads: int | None = 1,
    ) -> None:
        self.spec = spec
        self.block_ahead = bool(block_ahead)
        if blas_threads is not None and (
            isinstance(blas_threads, bool) or not isinstance(blas_threads, int) or blas_threads < 1
        ):
            raise SimulationError(
                f"blas_threads must be a whole number >= 1, or None, got {blas_threads!r}"
            )
        self.blas_threads = blas_threads
        self.lock_legs = lock_legs
        self.controller = controller
        self._used = False  # run() once per Simulator (a second run would start from the end)
        self._restored_partly = False  # a refused resume changed some parts (see run)
        params = spec.platform
        self.payload = spec.plant_payload
        self.plant_model = StewartModel(params.with_payload(spec.plant_payload))
        self.dynamics = StewartDynamics(self.plant_model)
        self.hydraulics = HydraulicPlant(spec.hydraulics)
        self.sensor = sensor_from_spec(spec.sensor)
        # the ship-motion estimator between the sensor and the reference (None: a perfect
        # sensor, whose readings are the truth, or an [estimator] with name = "none")
        self.estimator = estimator_from_spec(spec.estimator, self.sensor.params)
        # (reference, ship) of the last controller sample, or after a restore its arrays
        self._given: tuple[Any, ShipState] | GivenReference | None = None
        if faults is None:
            faults = FaultInjector(spec.faults, spec.hydraulics) if spec.faults else False
        self.faults = faults or None
        if supervisor is None:
            supervisor = supervisor_from_spec(
                spec.supervisor, params, spec.hydraulics, self.sensor.sample_rate
            )
        self.supervisor = supervisor or None
        motion = motion_from_spec(spec.ship_motion, "ship_motion")
        self.motion = self.faults.wrap_motion(motion) if self.faults else motion
        self.reference = ReferenceGenerator(params, check_stroke=False)
        check_sea(spec, self.motion, self.reference)  # a sea 10x beyond the stroke: refused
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
        # (the parameters' frozen arrays: read-only is a numba type of its own, and the
        # compiled loop's views of them are typed read-only too, PlantConstants, so that both
        # paths share one compiled plant_step, sample_row and measurement_arrays)
        self._base = geometry.base_hinges_in_ship
        self._top = geometry.platform_hinges_in_platform
        self._length_min = params.legs.length_min
        self._length_max = params.legs.length_max
        self.pose_platform_in_world = self.reference.pose_platform_in_world
        self._neutral = self.plant_model.neutral_pose()
        self._loop_data = self.plant_model.create_data()
        self._hyd_constants = self.hydraulics.compiled_constants()
        self._hyd_constants_nominal = self._hyd_constants
        self._supply = float(self._hyd_constants[2])
        self._perfect = self.sensor.is_perfect
        self._sensor_key: int | None = None  # the sample last measured (see _sensor_output)
        self._sensor_block = None  # (states, stamps) of the block, without faults
        self._sensor_state: ShipState | None = None
        self._references = None  # the references of the block's readings, ahead (or None)
        self._readings = None  # the block's (estimated) readings per sample, ahead (or None)
        self._measured_block: MeasuredShip | None = None  # their ship states, as arrays
        # the estimator's confidence gate (the ``estimator_confidence`` series): its gains at
        # the last controller sample, and per step of the block when computed ahead (or None)
        self._confidence_now = np.ones(6)
        self._confidence_steps: np.ndarray | None = None
        self._times_block = np.zeros(0)  # the block's step times [s]
        # the mechanism terms: evaluated every _mechanism_steps steps (see plant_step)
        self._mechanism_steps = int(spec.mechanism_steps)
        self._mechanism_interval = self._mechanism_steps * spec.step
        self._mechanism = np.zeros(MECH_SIZE)
        self._since_evaluation = 0
        nv = self.plant_model.nv
        # placeholders of the kernel's types: plant_step reads mass and bias only when told to
        self._no_mass, self._no_bias = np.zeros((nv, nv)), np.zeros(nv)
        h = self.hydraulics
        if (h.P1, h.P2, h.spool) != (slice(0, 6), slice(6, 12), slice(12, 18)):
            raise SimulationError("the compiled loop expects the state layout P1, P2, spool")
        self._supply_changes = bool(self.faults and self.faults.changes_supply)
        self._next_shift = self._next_shift_time()
        self._u_valve = np.zeros(6)
        self._neutral_translation = self._neutral.translation.copy()
        self._rotation_neutral = self._neutral.rotation.copy()
        pose_wp = self.pose_platform_in_world
        self._rotation_wp = pose_wp.rotation.copy()
        self._position_wp = pose_wp.translation.copy()
        self._last_loop_residual: float | None = None
        self._time_now = 0.0  # the step the loop is at (for the messages of a failure)
        self._imax = self.hydraulics.params.rated_current
        self._interval_entry = None  # (a law's interval kernel, its entry point)
        self._plan_limit = _PLAN_LEAST  # the samples of the supervisor's next plan
        self.compiled_steps = 0
        """Integration steps this Simulator took in the compiled loop (the rest: one at a
        time through the general composition; see ``block_ahead``)."""

    # ------------------------------------------------------------------ one step
    def _rk4(self, rotation, translation, xi, hyd, u, ship, ship_qs, j, h, out) -> int:
        """One RK4 step of the pose ``(rotation, translation)`` (the platform in the ship), its
        twist ``xi`` and the hydraulic state ``hyd`` from sample ``j`` of the ship-motion block
        (``ship_qs``: its free-flyer configurations): the tree's Pinocchio passes when the
        mechanism terms are due, then the compiled
        :func:`~stewart_pin.simulation._step.plant_step`, its results into the preallocated
        ``out`` = (rotation, translation, xi, hyd, leg lengths, leg rates, forces; the last
        three at the step's start). Returns the step's :class:`StepStatus`."""
        mechanism = self._mechanism
        evaluate = self._since_evaluation >= self._mechanism_steps or mechanism[MECH_VALID] < 0.5
        if evaluate:
            mass, bias = self.dynamics.tree_mass_and_bias(
                rotation, translation, xi, ship_qs[j], ship.twist[j], ship.acceleration[j]
            )
            self._since_evaluation = 0
        else:
            mass, bias = self._no_mass, self._no_bias
        dynamics = self.dynamics
        # (the compiled plant saturates the command at the rated current itself)
        code = plant_step(
            self._base, self._top, rotation, translation, xi, hyd, u, dynamics.tree.G, mass,
            bias, dynamics.blocks, h, self._length_min, self._hyd_constants, evaluate,
            self._since_evaluation * h, self._mechanism_interval, mechanism,
            self._neutral_translation, _TWIST_BOUND, _OFFSET_BOUND, *out,
        )  # fmt: skip
        if code == StepStatus.SINGULAR_MASS:
            raise DynamicsError("singular task-space mass matrix")
        self._since_evaluation += 1
        return code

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
        resume: bool = False,
    ) -> SimulationResult:
        """Integrate the closed loop for ``spec.duration``.

        Args:
            directory: Where to write the results (streamed; see
                :mod:`stewart_pin.simulation.results`); None keeps them in memory only.
            progress: True for a tqdm progress bar, or a callable given the simulated time.
            keep_series: Also return the series in memory (always True without a directory).
                With a directory and False, no series is held in memory: the result's
                ``series`` is empty and the metrics are read back from the file in blocks.
            resume: Continue the unfinished run in ``directory`` from its last checkpoint
                (see :meth:`resume`).

        Raises:
            SimulationDivergedError: the state left its physical bounds; with a directory,
                the results written so far are kept and marked partial first.
        """
        spec = self.spec
        if resume and directory is None:
            raise SimulationError("resume needs the results directory of the run")
        if self._used:
            raise SimulationError(
                "this Simulator has run already and holds that run's end state: build a new "
                "one for another run (Simulator(spec, controller), or runner.build_simulator), "
                "and continue an unfinished run with resume=True on a fresh one"
            )
        if self._restored_partly and not resume:
            raise SimulationError(
                "a resume of this Simulator was refused after part of the checkpoint had been "
                "restored into it, so it no longer holds a fresh start: build a new one for a "
                "fresh run (runner.build_simulator), or retry resume=True"
            )
        if directory is None:
            keep_series = True
        n_steps = int(round(spec.duration / spec.step))
        writer, start_step, state, events, wall_before = self._start(directory, resume, n_steps)
        self._used = True  # (a run refused before this point, e.g. a bad checkpoint: not used)
        self.stale_lock = writer.lock.stale if writer is not None else None
        try:
            with DeferredInterrupts() as interrupts, _blas_limited(self.blas_threads):
                result = self._loop(
                    writer, progress, keep_series, resume, n_steps, start_step, state, events,
                    wall_before, interrupts,
                )  # fmt: skip
        finally:
            if writer is not None and not writer.closed:
                writer.abandon()  # (a failure in the closing itself: the lock goes with it)
        if interrupts.received:  # in the last block or the closing: the run completed first
            raise RunInterrupted(
                f"{interrupts.name} received as the run ended: it completed, closed "
                f"{result.status}" + (f" in {result.directory}" if result.directory else ""),
                interrupts.received,
                result=result,
            )
        return result

    # ------------------------------------------------------------------ start, block, finish
    def _start(self, directory, resume: bool, n_steps: int):
        """Everything that can fail before a directory is touched, then the run's first state:
        restored from the checkpoint (``resume``) or the platform on its reference at rest.
        Returns ``(writer or None, first step, (pose, xi, hyd, u), events, wall time before)``.
        """
        spec = self.spec
        checkpoints = directory is not None and _can_checkpoint(self.controller)
        if directory is not None and spec.checkpoint_interval > 0.0 and not checkpoints:
            raise SimulationError(
                f"the controller {type(self.controller).__name__} has no get_state() and "
                "set_state(), so the run cannot be checkpointed: give it both, or set "
                "checkpoint_interval = 0"
            )
        if resume:
            lock = DirectoryLock(directory)  # before the checkpoint is read: one writer
            try:
                checkpoint = self._checked_checkpoint(directory, n_steps)
                # (from here a refusal may leave some parts restored: a retried resume
                # overwrites them all, a fresh run would start from them; see run)
                self._restored_partly = True
                state = LoopState(*self._restore(checkpoint))
                events = list(checkpoint["events"])
                wall_before = float(checkpoint["wall_time"])
            except BaseException:
                lock.release()
                raise
            writer = ResultsWriter.reopen(directory, int(checkpoint["samples"]), lock=lock)
            return writer, int(checkpoint["step"]), state, events, wall_before
        pose, xi, hyd = self.initial_state()
        if self.lock_legs:
            xi = np.zeros(6)
        self._mechanism[:] = 0.0
        self._since_evaluation = 0
        u = np.zeros(6)
        self._u_valve = u
        ship0 = self.motion.state(0.0)
        _, lengths0, *_ = legs_kernel(  # (C-ordered, as every caller passes it: one compile)
            self._base, self._top, np.ascontiguousarray(pose.rotation), pose.translation, _ZERO6
        )
        pressures0 = np.stack([hyd[self.hydraulics.P1], hyd[self.hydraulics.P2]], axis=1)
        # the controller starts from what it measures (a bumpless start: the loop was holding)
        self.controller.reset(
            Measurement(
                0.0, lengths0, pressures0, ship0, valve_currents=hyd[self.hydraulics.spool].copy()
            )
        )
        writer = ResultsWriter(directory, spec.to_toml_string()) if directory else None
        return writer, 0, LoopState(pose, xi, hyd, u), [], 0.0

    def _loop(
        self, writer, progress, keep_series, resume, n_steps, start_step, state, events,
        wall_before, interrupts,
    ) -> SimulationResult:  # fmt: skip
        """The blocks of :meth:`run` (checkpoints and signals between them), then
        :meth:`_finish`."""
        spec = self.spec
        h = spec.step
        chunk = _BLOCK
        memory: dict[str, _KeptSeries] = {name: _KeptSeries() for name in SERIES}
        bar = None
        if progress is True:
            from tqdm import tqdm

            bar = tqdm(total=n_steps, initial=start_step, unit="step", desc=spec.name,
                       leave=False)  # fmt: skip
        callback = progress if callable(progress) else None
        sink = (writer, memory if keep_series else None, callback)
        every = 0
        if self._checkpoints(writer):
            every = max(1, int(round(spec.checkpoint_interval / (chunk * h))))
        status, reason = "complete", ""
        error: BaseException | None = None
        stopped_at: int | None = n_steps  # a block boundary the loop ended at (None: inside)
        start = wallclock.perf_counter()
        self._time_now = start_step * h
        try:
            for block in range(start_step, n_steps, chunk):
                if interrupts.received:
                    stopped_at = block
                    raise RunInterrupted(
                        f"stopped by {interrupts.name} at t = {block * h:.4f} s",
                        interrupts.received,
                    )
                if every and block > start_step and (block // chunk) % every == 0:
                    writer.flush()
                    self._write_checkpoint(
                        writer, block, *state, events,
                        wall_before + wallclock.perf_counter() - start,
                    )  # fmt: skip
                count = min(chunk, n_steps - block)
                state = self._block(block, count, state, events, sink)
                if bar is not None:
                    bar.update(count)
        except RunInterrupted as interrupt:
            status, reason, error = "partial", str(interrupt), interrupt
        except KeyboardInterrupt as interrupt:
            status, reason = "partial", f"interrupted at t = {self._time_now:.4f} s"
            error = interrupt
            stopped_at = None  # (inside a block: the last periodic checkpoint stands)
        except ResultsWriteError as failure:
            status, reason, error = "partial", str(failure), failure
            stopped_at = None
        except SimulationDivergedError as diverged:
            status, reason, error = "partial", str(diverged), diverged
            stopped_at = None
        except StewartPinError as failure:
            status, reason = "partial", f"t = {self._time_now:.4f} s: {failure}"
            error = SimulationDivergedError(str(failure), self._time_now, {})
            stopped_at = None
        except Exception as failure:  # a bug: keep what was written, marked partial, re-raise
            status, reason = "partial", f"t = {self._time_now:.4f} s: internal error: {failure!r}"
            error = failure
            stopped_at = None
        finally:
            if bar is not None:
                bar.close()
        wall = wall_before + wallclock.perf_counter() - start
        # (a block left inside: ``state`` is its start's, used only at a block boundary)
        return self._finish(
            writer, memory, keep_series, resume, status, reason, error, stopped_at, state,
            events, wall,
        )  # fmt: skip

    def _block_ahead(self, block: int, count: int):
        """What the block needs before its first step: the true ship motion of its steps (and
        the index of a non-finite sample, -1: none), their times, the ship's free-flyer
        configurations, and what is exogenous to the plant computed ahead (the references of a
        perfect sensor, or the readings of a real one; see ``block_ahead``)."""
        h = self.spec.step
        ship = self.motion.sample_steps(block, count, h)  # (a harmonic sea: from its basis)
        times_array = ship.time
        bad_sample = _first_non_finite(ship)  # (the states are then built unchecked)
        times = times_array.tolist()  # (Python floats: cheaper scalar arithmetic)
        ship_qs = np.concatenate([ship.position, _quaternions(ship.rotation)], axis=1)
        faults = self.faults
        # the references of the true ship states, ahead (a perfect sensor reads them; a
        # sample a sensor fault acts on is not valid, and left to the general composition)
        self._references = (
            self.reference.block(ship.rotation, ship.position, ship.twist, ship.acceleration)
            if self.block_ahead and self._perfect
            else None
        )
        self._supply_block = (
            faults.supply_block(times_array) if self._supply_changes
            else np.full(count, float(self._hyd_constants_nominal[HYD_SUPPLY]))
        )  # fmt: skip
        # an imperfect sensor's readings of the block, measured at once (up to a bad sample;
        # a reading that cannot be built leaves it to the sample's own call); with faults:
        # only ahead (the sensor faults applied there, see _readings_ahead)
        self._times_block = times_array
        self._measured_block = None
        if self._references is not None:  # (the true states read on time, up to a bad one)
            valid = np.ones(count, dtype=bool)
            if bad_sample >= 0:
                valid[bad_sample:] = False
            if faults is not None and faults.acts_on_sensor:
                valid &= [not faults.sensor_fault_at(t) for t in times]
            self._measured_block = MeasuredShip(
                ship.rotation, ship.position, ship.twist, ship.acceleration, times_array, valid,
                np.zeros(count, dtype=np.int64),
            )
        self._sensor_block = self._readings = None
        if not self._perfect and (faults is None or self.block_ahead):
            ahead = times_array if bad_sample < 0 else times_array[:bad_sample]
            if self.block_ahead:  # (the same outputs as arrays; a non-finite one: as below)
                samples = self.sensor.measure_block_arrays(ahead, self.motion)
                if not samples.nan.any():
                    self._sensor_block = (_SampleStates(samples), samples.stamps)
                    self._readings_ahead(block, times_array, ship, samples)
            else:
                try:
                    self._sensor_block = self.sensor.measure_block(ahead, self.motion)
                except NonFiniteError:
                    self._sensor_block = None
        return ship, bad_sample, times, ship_qs

    def _block(self, block: int, count: int, state: LoopState, events: list, sink) -> LoopState:
        """The ``count`` steps of one block from ``state``: controller
        samples, plant steps, output samples into ``sink`` ``(writer or None, the series in
        memory or None, progress callback or None)``. Returns the state at the block's end.
        With a compiled law (:meth:`_compiled_law`) the steps run in the compiled loop
        (:meth:`_block_compiled`), else one at a time (:meth:`_general_step`)."""
        ahead = self._block_ahead(block, count)
        pose, xi, hyd, u = state
        # the state in two sets of buffers of this block, swapped after each general step (a
        # step reads one set and writes the other); nothing kept beyond a step aliases them:
        # an output sample copies what it keeps, the end state returned is this block's
        current = (
            np.array(pose.rotation, dtype=float, order="C"),
            np.array(pose.translation, dtype=float),
            np.array(xi, dtype=float),
            np.array(hyd, dtype=float),
        )
        spare = (np.empty((3, 3)), np.empty(3), np.empty(6), np.empty(current[3].shape[0]))
        buffers = [current, spare, (np.empty(6), np.empty(6), np.empty(6)), u]
        if self._compiled_law() is not None:
            self._block_compiled(block, count, ahead, buffers, events, sink)
        else:
            for j in range(count):
                self._general_step(block, j, ahead, buffers, events, sink)
        if self._confidence_steps is not None:  # (the gains in effect at the block's end)
            self._confidence_now = self._confidence_steps[count - 1].copy()
            self._confidence_steps = None
        rotation, translation, xi, hyd = buffers[0]
        return LoopState(pin.SE3(rotation, translation), xi, hyd, buffers[3])

    def _general_step(self, block: int, j: int, ahead, buffers: list, events, sink) -> None:
        """Step ``j`` of the block through the general composition: the controller sample
        (:meth:`_control`), the plant step (:meth:`_rk4`), the output sample; ``buffers`` =
        ``[current, spare, (lengths, rates, forces), u]``, updated."""
        ship, bad_sample, times, ship_qs = ahead
        writer, memory, callback = sink
        h = self.spec.step
        current, spare, outputs, u = buffers
        lengths, rates, force = outputs
        step = block + j
        time_now = self._time_now = times[j]
        rotation, translation, xi, hyd = current
        if j == bad_sample:
            _raise_non_finite(ship, j, time_now)
        if time_now >= self._next_shift:
            self._apply_payload(time_now, events)
        if step % self.substeps == 0:
            u = buffers[3] = self._control(time_now, rotation, translation, hyd, ship, j, events)
        if self._supply_changes:
            self._supply_at(time_now)
        if self.lock_legs:
            _, lengths, *_ = legs_kernel(self._base, self._top, rotation, translation, xi)
            rates, force = _ZERO6, self.hydraulics.force(hyd, lengths, _ZERO6)
            code = 1
        else:
            code = self._rk4(rotation, translation, xi, hyd, self._u_valve, ship, ship_qs, j, h,
                             spare + outputs)  # fmt: skip
        if step % self.output_every == 0:
            sample = self._sample(
                time_now, rotation, translation, hyd, u, ship, j, ship_qs[j],
                lengths.copy(), rates.copy(), force.copy(),
                loop=(step % (50 * self.output_every) == 0),
            )  # fmt: skip
            if writer is not None:
                writer.append(sample)
            if memory is not None:
                for name, value in sample.items():
                    memory[name].append(value)
        if not self.lock_legs:
            buffers[0], buffers[1] = current, spare = spare, current
        if code:  # (the compiled step checked the new state: 0 is sound)
            self._check(time_now + h, current[1], current[2], current[3])
        if callback is not None:
            callback(time_now + h)


    # ------------------------------------------------------------------ the compiled loop
    def _compiled_law(self):
        """Whether this block runs in the compiled loop: the controller offers a compiled law
        (:meth:`controllers.base.BaseController.compiled_law`; it may decline a sample, which
        then goes through :meth:`_general_step`), the references of the block's measured ship
        states are computed ahead, no leg lock (that runs one step at a time), and every
        command and valve fault has a compiled twin
        (:meth:`.FaultInjector.compiled_twins`). Returns the controller's ``compiled_law`` or
        None."""
        offer = getattr(self.controller, "compiled_law", None)
        if (
            offer is None
            or not self.block_ahead
            or self._references is None
            or self._measured_block is None
            or (self.faults is not None and not self.faults.compiled_twins())
            or self.lock_legs
        ):
            return None
        return offer

    def _compiled_bundles(self, ahead, buffers: list, rows: np.ndarray, inputs, samples,
                          start: int):  # fmt: skip
        """The compiled loop's bundles from the present state (``None`` when the controller
        or the supervisor is not in a state the compiled samples start from): a
        :class:`_CompiledSet`. ``inputs`` is the block's :meth:`_compiled_block_inputs`, or
        None before the block's first quiet set (then made for the controller ``samples``
        left); a set of the supervisor's plan (:meth:`_supervisor_plan`, the set starting at
        step ``start`` of the block) has inputs of its own.
        The bundles are packed (:func:`stewart_pin.packed.pack`): copies of the loop's and
        its parts' arrays, which :meth:`_compiled_sync` copies back."""
        supervisor = self.supervisor
        quiet = supervisor.quiet_bundle() if supervisor is not None else _unsupervised_quiet()
        given = self._given_arrays()
        # the supervisor's plan when it acts, or when a sensor fault acts on the next reading
        # (computed ahead: the supervisor's full checks of it, from the plan)
        planned = supervisor is not None and (
            quiet is None or (len(samples) > 0 and not self._measured_block.valid[samples[0]])
        )
        if given is None or (planned and not _plannable(supervisor)):
            return None  # (before the law's: a supervisor not in a state to plan from)
        law = self.controller.compiled_law(self.controller_period)
        if law is None:
            return None
        plan = None
        if planned:  # (its plan of the samples, ahead)
            plan = self._supervisor_plan(ahead, samples, start)
            if plan is None:
                return None
            quiet = supervisor.planned_bundle()
        current, spare, (lengths, rates, force), u = buffers
        nv = self.plant_model.nv
        plant = PlantBuffers(
            *current, *spare, lengths, rates, force, self._mechanism,
            np.array([self._since_evaluation], dtype=np.int64), np.array(self._u_valve,
            dtype=float), np.array(u, dtype=float), self._hyd_constants, self.dynamics.tree.G,
            np.zeros((nv, nv)), np.zeros(nv),
        )  # fmt: skip
        constants = PlantConstants(
            self._base, self._top, self.dynamics.blocks, float(self._length_min),
            float(self.spec.step), float(self._mechanism_interval), self._mechanism_steps,
            self.substeps, self.output_every, self._neutral_translation, self._rotation_neutral,
            _TWIST_BOUND, _OFFSET_BOUND, self._rotation_wp, self._position_wp, float(self._imax),
            self.supervisor is not None,
        )  # fmt: skip
        taken = GivenBuffers(*(np.array(value, dtype=float, order="C") for value in given))
        call, views = pack_loop_set(
            (constants, plant, taken, quiet, self._fault_tables()), (law.constants, law.state)
        )
        # (after the copies: the law's block may use the model's buffers)
        if plan is not None:  # (the law's terms ahead at the references the plan gives)
            inputs = self._compiled_block_inputs(
                ahead, plan.measured, plan.references,
                law.block(plan.samples, ReferenceBlock(tuple(plan.references)),
                          plan.measured), rows,  # fmt: skip
            )  # fmt: skip
        elif inputs is None:
            references = self._references
            inputs = self._compiled_block_inputs(
                ahead, self._measured_block, ReferenceArrays(
                    references.rotations, references.translations, references.twists,
                    references.accelerations, references.leg_lengths, references.leg_rates,
                    references.leg_accelerations,
                ), law.block(samples, references, self._measured_block), rows,
            )  # fmt: skip
        _, plant_views, given_views, quiet_views, fault_views, _, state_views = views
        return _CompiledSet(
            law, (inputs[0], call, self.dynamics.tree.packed), inputs, plant, plant_views,
            given_views, quiet, quiet_views, state_views, fault_views, plan,
        )  # fmt: skip

    def _supervisor_plan(self, ahead, samples: np.ndarray, start: int) -> SupervisorPlan | None:
        """The supervisor's plan of the block's controller ``samples`` left
        (:func:`._supervisor_plan.plan_samples`; None: its first sample cannot be planned):
        each sample's reading as :meth:`_control` gives it (the block's readings computed
        ahead; with a perfect sensor the true state, a sample a sensor fault acts on not
        planned), the supply it measures (the step's before) and the reference of the ship
        state the supervisor passes on (computed ahead for the reading's, else by the
        generator)."""
        ship = ahead[0]
        references, readings = self._references, self._readings
        valid = self._measured_block.valid
        supply_before = self._supply  # (a sample at the set's first step: the step before)
        supply_block = self._supply_block
        generator = self.reference

        def sample_input(j: int):
            if readings is not None:
                reading = readings[j]
                if reading is None:
                    return None
            elif not valid[j]:  # (a sensor fault's sample: the injector reads it itself)
                return None
            else:
                reading = SensorReading(self._ship_at(ship, j), float(self._times_block[j]))

            def reference_of(measured: ShipState, needed: bool) -> Reference:
                if measured is reading.ship or not needed:
                    return references.at(j)  # (not read when not needed)
                return generator(measured)

            return reading, reference_of

        def supply_at(j: int) -> float:
            return supply_before if j == start else float(supply_block[j - 1])

        return plan_samples(
            self.supervisor, samples, self._times_block, sample_input, supply_at,
            self.controller_period, self._measured_block, references, self._plan_limit,
        )  # fmt: skip

    def _fault_tables(self) -> FaultTables:
        """The run's faults as the compiled loop reads them (:mod:`.faults.compiled`): the
        block's supply pressure per step, the command and valve faults' tables (empty
        without faults) and the stuck spools' memory."""
        faults, h = self.faults, self.hydraulics
        if faults is None:
            command, valve = np.zeros((0, 5)), np.zeros((0, 6))
            held, holding = np.zeros(0), np.zeros(0, dtype=bool)
        else:
            command, valve = faults.command_table(), faults.valve_table()
            held, holding = faults.valve_memory()
        return FaultTables(self._supply_block, command, valve, held, holding, np.zeros(6),
                           h.spool.start, h.spool_rate.start)  # fmt: skip

    def _compiled_block_inputs(self, ahead, measured: MeasuredShip,
                               references: ReferenceArrays, law_block,
                               rows: np.ndarray) -> tuple:  # fmt: skip
        """What the compiled calls of a block read only, packed in one set
        (:data:`._step.LOOP_BLOCK_BUNDLES`; once per block with the supervisor quiet, once
        per plan of it): the true ship motion, the ship states the controller gets and
        their references, the step times and the output ``rows`` (written by the calls),
        then the law's block inputs (``law_block``). Returns ``(packed, rows)``: the set and
        its view of the rows (where the calls write theirs)."""
        ship = ahead[0]
        packed, views = pack_loop_set((
            ShipBlock(ship.rotation, ship.position, ship.rpy, ahead[3], ship.twist,
                      ship.acceleration),
            measured, references, BlockSteps(self._times_block, rows),
        ), (law_block,))  # fmt: skip
        return packed, views[3].rows

    def _compiled_sync(self, compiled: _CompiledSet, buffers: list) -> None:
        """What the compiled samples changed, back into the simulator, the controller and
        the supervisor (before a general step, at the block's end, on an error): the packed
        arrays copied back into their owners' (the Pinocchio pass's inputs excepted), then
        the counters and the last sample's figures."""
        plant = compiled.plant
        copy_back(plant, compiled.plant_originals, skip=_PLANT_INPUTS)
        copy_back(compiled.supervisor, compiled.supervisor_originals)
        copy_back(compiled.state, compiled.law.state)
        self._since_evaluation = int(plant.counters[0])
        self._u_valve = plant.u_valve.copy()
        buffers[3] = plant.u_sent.copy()
        self._given = GivenReference(*(value.copy() for value in compiled.given))
        compiled.law.sync()
        measured, references = self._measured_block, self._references
        j = int(compiled.supervisor.scalars[Q_LAST_SAMPLE])
        if self.faults is not None:
            self._fault_sync(compiled, j)
        if self.supervisor is None:
            return
        plan = compiled.plan
        if plan is not None:
            # (a plan taken to its last sample: the next one twice as long; one cut short by
            # the plant: the shortest again)
            whole = int(plan.samples[-1]) == j and compiled.supervisor.scalars[Q_TAKEN] > 0.0
            self._plan_limit = min(2 * self._plan_limit, _PLAN_MOST) if whole else _PLAN_LEAST
            plan.take(self.supervisor, compiled.supervisor_originals)
            return
        self.supervisor.quiet_sync(
            compiled.supervisor_originals,
            lambda: ShipState.from_arrays_checked(
                measured.rotation[j], measured.position[j], measured.twist[j],
                measured.acceleration[j],
            ),
            lambda: pin.SE3(references.rotations[j], references.translations[j]),
        )  # fmt: skip

    def _fault_sync(self, compiled: _CompiledSet, j: int) -> None:
        """What the compiled samples changed of the faults' state, back into the injector and
        the simulator: the stuck spools' memory, the supply pressure of the last step taken
        (as :meth:`_supply_at` left it), and the sensor's memory of the last reading taken
        (``j``, -1: none) when a sensor fault may need it."""
        faults, tables = self.faults, compiled.faults
        faults.set_valve_memory(tables.held, tables.holding)
        self._supply_at_pressure(float(compiled.plant.hyd_constants[HYD_SUPPLY]))
        if (
            j >= 0 and faults.acts_on_sensor and self._readings is None
            and compiled.supervisor.scalars[Q_TAKEN] > 0.0
        ):  # (the readings ahead went through the faults already: their memory is the block's)
            measured = self._measured_block
            faults.remember_reading(
                ShipState.from_arrays_checked(measured.rotation[j], measured.position[j],
                                              measured.twist[j], measured.acceleration[j]),
                float(self._times_block[j]),
            )  # fmt: skip

    def _fault_stop(self, block: int, j: int, last: int) -> tuple[int, int]:
        """Where the compiled call from step ``j`` of the block stops for the faults, and the
        controller sample whose fault events it logs: ``(stop, logged)`` (``logged`` -1:
        none). A load shift's step goes to the general composition (the model changes); the
        first controller sample that logs a fault's injection or clearance (:meth:`_command`)
        ends a compiled call, which logs its events after it (no other event comes from a
        compiled sample), so the events keep the general composition's order. ``last``: the
        step the call must stop at anyway."""
        faults = self.faults
        if faults is None:
            return last, -1
        times = self._times_block
        stop = last
        if math.isfinite(self._next_shift):
            stop = min(stop, max(j, int(np.searchsorted(times, self._next_shift))))
        event = faults.next_event_time()
        if math.isfinite(event):
            at = max(j, int(np.searchsorted(times, event)))
            at += (-(block + at)) % self.substeps  # (the first controller sample from there)
            if at < stop:
                return at + 1, at
        return stop, -1

    def _block_compiled(self, block: int, count: int, ahead, buffers: list, events, sink):
        """The block's steps in the compiled loop: per mechanism interval the plant's
        Pinocchio pass, then one compiled call (the law's ``interval`` kernel) for the
        interval's steps; a sample it gives back goes through :meth:`_general_step`, and the
        loop goes on after it."""
        ship, bad_sample, times, ship_qs = ahead
        h = self.spec.step
        callback = sink[2]
        first = (-block) % self.output_every
        rows = np.empty((max(0, -(-(count - first) // self.output_every)), ROW_WIDTH))
        samples = np.arange((-block) % self.substeps, count, self.substeps)
        law_inputs = None
        compiled = None
        k = pushed = 0
        j = 0
        last = count if bad_sample < 0 else bad_sample
        stop, logged = self._fault_stop(block, j, last)
        given_back = -1  # a step the compiled loop gave back (the general path takes it)
        mapped = False  # the last call stopped for the pass with its tree map written
        valid = self._measured_block.valid
        try:
            while j < count:
                # (no set is built for a step whose controller sample the compiled loop would
                # give back: one not valid ahead, a sensor fault's or a rejected reading's)
                if (
                    j < stop and compiled is None and j != given_back
                    and not self._invalid_sample_from(block, j, count, valid)
                ):  # fmt: skip
                    compiled = self._compiled_bundles(ahead, buffers, rows, law_inputs,
                                                      samples[samples >= j], j)  # fmt: skip
                    if compiled is not None and compiled.plan is None and law_inputs is None:
                        law_inputs = compiled.inputs
                    if compiled is not None and compiled.inputs[1] is not rows:
                        # (the set's inputs, and where its calls write their rows: those of
                        # the calls before out first)
                        pushed = self._emit_rows(rows, pushed, k, block, ship_qs, sink)
                        rows = compiled.inputs[1]
                    # new bundle objects: their first call is typed by the dispatcher, which
                    # checks every argument (and compiles if a type differs); the entry point
                    # (no checks) serves only the later calls on these same objects
                    self._interval_entry = None
                if j >= stop or compiled is None or j == given_back:
                    mapped = False
                    if compiled is not None:  # (a fault's step after a logged one: the set's
                        # state back into the simulator first, so the general step goes on
                        # from it; a load shift there replaces the dynamics the set holds)
                        self._compiled_sync(compiled, buffers)
                        compiled = None
                    pushed = self._emit_rows(rows, pushed, k, block, ship_qs, sink)
                    self._general_step(block, j, ahead, buffers, events, sink)
                    j += 1
                    if self.faults is not None:
                        stop, logged = self._fault_stop(block, j, last)
                    continue
                law, plant = compiled.law, compiled.plant
                evaluate = bool(
                    plant.counters[0] >= self._mechanism_steps
                    or plant.mechanism[MECH_VALID] < 0.5
                )
                # (the interval kernel mapped the tree at its stop, into this set's tree: the
                # dynamics' own, unless a general step since has replaced them)
                if evaluate and mapped and compiled.arguments[2] is self.dynamics.tree.packed:
                    mass, bias = self.dynamics.tree_mass_and_bias_mapped()
                elif evaluate:
                    mass, bias = self.dynamics.tree_mass_and_bias(
                        plant.rotation, plant.translation, plant.xi, ship_qs[j], ship.twist[j],
                        ship.acceleration[j],
                    )  # fmt: skip
                mapped = False
                if evaluate:
                    plant.mass[...] = mass
                    plant.bias[...] = bias
                    plant.g_map[...] = self.dynamics.tree.G
                started, row = j, k
                interval = self._interval_entry
                if interval is None or interval[0] is not law.interval:
                    interval = (law.interval, law.interval)
                plan = compiled.plan
                until = stop if plan is None else min(stop, plan.until)
                status, j, k = interval[1](
                    *compiled.arguments, j, until, block, k, evaluate,
                    float(plant.hyd_constants[HYD_SUPPLY]), self.controller_period,
                )  # fmt: skip
                self.compiled_steps += j - started
                if plan is not None and k > row:  # (the kernel writes the normal mode's code)
                    steps = np.rint(rows[row:k, ROW_TIME] / h).astype(np.int64) - block
                    rows[row:k, ROW_MODE] = plan.modes[steps]
                if interval[1] is law.interval:  # (compiled or loaded now: its entry point)
                    self._interval_entry = (law.interval, _entry_point(law.interval))
                self._time_now = times[min(j, count - 1)]
                if callback is not None and j > 0:
                    callback(times[j - 1] + h)
                if status == LoopStatus.DONE and logged >= 0 and j == logged + 1:
                    events.extend(self.faults.events(times[logged]))
                    stop, logged = self._fault_stop(block, j, last)
                    if j < until:
                        continue
                if status == LoopStatus.DONE and j == until < stop:
                    # the plan's end (the supervisor may be quiet from here, or a longer
                    # plan): the supervisor in its state there, and a new set
                    self._compiled_sync(compiled, buffers)
                    compiled = None
                    continue
                if status == LoopStatus.MECHANISM_MAPPED:
                    mapped = True  # (the next iteration is this set's pass and call: j < stop)
                    continue
                if status == LoopStatus.MECHANISM_DUE or (
                    status == LoopStatus.DONE and j == count
                ):
                    continue  # (DONE before the block's end: the general step's, after a sync)
                failed = status == LoopStatus.SINGULAR or status == LoopStatus.STATE_CHECK
                if failed and started <= logged and (
                    logged <= j if status == LoopStatus.SINGULAR else logged < j
                ):
                    # the fault's sample was taken before its step failed: its events, which
                    # the general composition logs before the step
                    events.extend(self.faults.events(times[logged]))
                self._compiled_sync(compiled, buffers)
                compiled = None
                given_back = j
                if status == LoopStatus.SINGULAR:
                    raise DynamicsError("singular task-space mass matrix")
                if status == LoopStatus.STATE_CHECK:
                    self._time_now = times[j - 1]
                    self._check(times[j - 1] + h, plant.translation, plant.xi, plant.hyd)
        finally:
            if compiled is not None:
                self._compiled_sync(compiled, buffers)
            self._emit_rows(rows, pushed, k, block, ship_qs, sink)

    def _invalid_sample_from(self, block: int, j: int, count: int, valid: np.ndarray) -> bool:
        """Whether the first controller sample from step ``j`` of the block (``count``
        steps) is one the compiled loop gives back untouched (not ``valid`` in the block's
        measured states): the steps up to it go through the general composition at once (a
        set built for them would be given back at that sample: every bundle packed and a
        kernel called for nothing, per faulty sample)."""
        sample = j + (-(block + j)) % self.substeps
        if sample >= count or valid[sample]:
            return False
        # (a supervisor that plans passes the block's readings on itself, a sensor fault's
        # too; with a perfect sensor the injector reads the faulty samples itself)
        supervisor = self.supervisor
        return not (self._readings is not None and supervisor is not None
                    and _plannable(supervisor))  # fmt: skip

    def _emit_rows(self, rows: np.ndarray, start: int, stop: int, block: int, ship_qs,
                   sink) -> int:  # fmt: skip
        """The compiled loop's output rows ``start <= k < stop`` into the sink, their loop
        residuals (Pinocchio, every 50th output sample, as :meth:`_sample`) filled in first.
        Returns ``stop``."""
        if stop <= start:
            return stop
        writer, memory, _ = sink
        h = self.spec.step
        chunk = rows[start:stop]
        steps = np.rint(chunk[:, ROW_TIME] / h).astype(np.int64)
        due = steps % (50 * self.output_every) == 0
        if self._last_loop_residual is None:
            due[0] = True
        # the residual at the rows it is due, held over the rows after each (as _sample does)
        after = 0
        for i in np.flatnonzero(due).tolist():
            chunk[after:i, ROW_LOOP_RESIDUAL] = self._last_loop_residual
            row = chunk[i]
            pose = pin.SE3(row[ROW_POSE_ROTATION:ROW_POSE_ROTATION + 9].reshape(3, 3),
                           row[ROW_POSE_TRANSLATION:ROW_POSE_TRANSLATION + 3])  # fmt: skip
            q = self.plant_model.tree_map_raw(pose, _ZERO6, ship_qs[steps[i] - block]).q
            position_residual, _, _ = self.plant_model.loop_residuals(self._loop_data, q)
            self._last_loop_residual = float(np.abs(position_residual).max())
            after = i
        chunk[after:, ROW_LOOP_RESIDUAL] = self._last_loop_residual
        if self._confidence_steps is not None:
            chunk[:, ROW_CONFIDENCE : ROW_CONFIDENCE + 6] = self._confidence_steps[steps - block]
        else:
            chunk[:, ROW_CONFIDENCE : ROW_CONFIDENCE + 6] = self._confidence_now
        columns = {}
        for name, (width, _, _) in SERIES.items():
            column = _ROW_COLUMNS[name]
            columns[name] = chunk[:, column] if width == 0 else chunk[:, column:column + width]
        if writer is not None:
            writer.append_rows(columns, stop - start)
        if memory is not None:
            for name, values in columns.items():
                memory[name].extend_rows(values)
        return stop

    def _finish(
        self, writer, memory, keep_series, resume, status, reason, error, stopped_at, state,
        events, wall,
    ) -> SimulationResult:  # fmt: skip
        """The run's closing: the series flushed (and the last checkpoint, at a block
        boundary), the metrics, the status; the loop's error raised after it."""
        spec = self.spec
        directory = writer.directory if writer is not None else None
        events.sort(key=lambda e: e["time"])
        stroke = (self._length_min, self._length_max)
        rated = self.hydraulics.params.rated_current
        if writer is not None:
            try:
                if isinstance(error, ResultsWriteError):
                    raise error
                end_time = self._close_series(writer, stopped_at, *state, events, wall)
            except ResultsWriteError as failure:
                writer.fail(str(failure))
                raise failure from None
            except Exception as failure:  # (never left "running": marked partial, re-raised)
                writer.fail(f"the closing failed: {failure}")
                raise
            samples = writer.samples
        else:
            samples = len(memory["time"])
            end_time = float(memory["time"][-1]) if samples else math.nan
        if samples == 0:
            if writer is not None:
                writer.close(None, events, "partial", reason=reason or "no sample written")
            if error is not None:
                raise error
            raise SimulationError("the run wrote no sample (duration shorter than one step?)")
        # a complete run: the transient as given; one that stopped before its end (diverged,
        # interrupted): at most its second half, so that its metrics cover some time
        if status == "complete" and end_time > spec.transient:
            window = spec.transient
        else:
            window = min(spec.transient, 0.5 * end_time)
        if writer is not None:
            try:
                metrics = writer.metrics(window, rated, stroke, gate=self._has_gate())
                if resume and keep_series:
                    series = writer.read_series()
                elif keep_series:
                    series = {name: np.asarray(v, dtype=float) for name, v in memory.items()}
                else:
                    series = {}
                writer.close(
                    metrics.to_dict(),
                    events,
                    status,
                    reason=reason,
                    simulated_time=end_time,
                    wall_time=wall,
                )
            except ResultsWriteError as failure:
                writer.fail(str(failure))
                raise failure from None
            except Exception as failure:
                writer.fail(f"the closing failed: {failure}")
                raise
        else:
            series = {name: np.asarray(values, dtype=float) for name, values in memory.items()}
            metrics = compute_metrics(series, window, rated, stroke, self._has_gate())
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
            end_time,
            self.stale_lock,
        )

    def _has_gate(self) -> bool:
        """Whether the run's estimator has a confidence gate (its metrics then report it)."""
        return self.estimator is not None and bool(getattr(self.estimator, "gated", False))

    def resume(
        self,
        directory: str | Path,
        progress: bool | Callable[[float], None] = False,
        keep_series: bool = False,
    ) -> SimulationResult:
        """Continue the unfinished run in ``directory`` from its last checkpoint.

        The simulator must be built from the directory's ``run.toml`` (see
        :func:`stewart_pin.runner.resume`); the series is then the same, bit for bit, as an
        uninterrupted run's.

        Raises:
            ResultsError: no usable checkpoint, a complete run, or another run's spec.
        """
        return self.run(directory, progress=progress, keep_series=keep_series, resume=True)

    # ------------------------------------------------------------------ checkpoints
    def _close_series(self, writer, stopped_at, pose, xi, hyd, u, events, wall) -> float:
        """Flush the series and, when the state is at a block boundary (the end, or where a
        signal stopped the loop), write the checkpoint that resumes from there: the first
        steps of the crash-consistent closing (:mod:`.results`). Returns the last sample's
        time (NaN: none)."""
        writer.flush()
        samples = writer.samples
        if stopped_at is not None and samples and self._checkpoints(writer):
            self._write_checkpoint(writer, stopped_at, pose, xi, hyd, u, events, wall)
        if not samples:
            return math.nan
        return float(np.float64((samples - 1) * self.output_every) * self.spec.step)

    def _checkpoints(self, writer) -> bool:
        """Whether this run writes checkpoints: into a directory, every
        ``spec.checkpoint_interval`` (> 0) s; with 0, none at all, not even the closing one
        (the controller then need not have a state that encodes)."""
        return writer is not None and self.spec.checkpoint_interval > 0.0

    def _layout(self, n_steps: int) -> CheckpointLayout:
        return CheckpointLayout(
            spec_toml=self.spec.to_toml_string(),
            n_steps=n_steps,
            block=_BLOCK,
            output_every=self.output_every,
            step=self.spec.step,
            hyd_size=int(self.hydraulics.n_state),
            mech_size=MECH_SIZE,
            mechanism_steps=self._mechanism_steps,
        )

    def _checked_checkpoint(self, directory, n_steps: int) -> dict[str, Any]:
        """The directory's checkpoint, checked against this run and the series on disk
        before anything is changed (see :mod:`.checkpoint`)."""
        if read_status(directory).get("status") == "complete":
            raise ResultsError(f"{directory}: the run is complete; nothing to resume")
        checkpoint = read_checkpoint(directory)
        layout = self._layout(n_steps)
        validate_checkpoint(
            checkpoint,
            layout,
            controller=self.controller,
            supervisor=self.supervisor,
            faults=self.faults,
            estimator=self.estimator,
        )
        try:
            PayloadParams.from_dict(checkpoint["payload"], "payload")
        except (StewartPinError, TypeError, ValueError, KeyError) as failure:
            raise CheckpointError(f"checkpoint field payload: {failure}") from None
        samples = int(checkpoint["samples"])
        last = layout.time_of_sample(samples - 1) if samples else None
        check_series_for_resume(directory, samples, last)
        return checkpoint

    def checked_resume_point(self, directory: str | Path) -> float:
        """The simulated time [s] ``directory``'s checkpoint resumes this run from, after the
        checks a resume makes (nothing is changed; the lock is not taken).

        Raises:
            ResultsError: no checkpoint, or one that does not fit the run or its series.
        """
        n_steps = int(round(self.spec.duration / self.spec.step))
        checkpoint = self._checked_checkpoint(directory, n_steps)
        return float(checkpoint["step"]) * self.spec.step

    def _write_checkpoint(self, writer, step, pose, xi, hyd, u, events, wall) -> None:
        state = {
                "spec": self.spec.to_toml_string(),
                "step": int(step),
                "samples": writer.samples,
                "rotation": pose.rotation.copy(),
                "translation": pose.translation.copy(),
                "xi": np.array(xi),
                "hyd": np.array(hyd),
                "u": np.array(u),
                "u_valve": np.array(self._u_valve),
                "mechanism": self._mechanism.copy(),
                "since_evaluation": int(self._since_evaluation),
                "last_loop_residual": self._last_loop_residual,
                "given": self._given_state(),
                "estimator_confidence": self._confidence_now.copy(),
                "controller": self.controller.get_state(),
                "supervisor": self.supervisor.get_state() if self.supervisor else None,
                "faults": self.faults.get_state() if self.faults else None,
                "sensor_unit": self.sensor.get_state(),
                "estimator": self.estimator.get_state() if self.estimator else None,
                "payload": self.payload.to_dict(),
                "events": list(events),
                "wall_time": float(wall),
        }  # fmt: skip
        path = writer.directory / CHECKPOINT
        try:
            ensure_space(path, 64 << 10)
            write_checkpoint(writer.directory, state)
        except OSError as error:
            writer.broken = True
            raise write_error(path, error) from None

    def _given_state(self) -> dict[str, np.ndarray] | None:
        """The checkpoint's ``given``: :meth:`_given_arrays` as named copies (None: none)."""
        given = self._given_arrays()
        if given is None:
            return None
        return {name: np.array(value, dtype=float) for name, value in given._asdict().items()}

    def _restore(self, checkpoint: dict[str, Any]):
        try:
            payload = PayloadParams.from_dict(checkpoint["payload"], "payload")
            if payload != self.payload:
                self._set_payload(payload)
            self._next_shift = self._next_shift_time()
            if self._supply_changes and checkpoint["step"] > 0:
                # the first sample after the checkpoint sees the supply of the step before it
                self._supply_at((checkpoint["step"] - 1) * self.spec.step)
            pose = pin.SE3(checkpoint["rotation"], checkpoint["translation"])
            xi, hyd, u = checkpoint["xi"], checkpoint["hyd"], checkpoint["u"]
            self._u_valve = checkpoint["u_valve"]
            self._mechanism = np.array(checkpoint["mechanism"], dtype=float)
            self._since_evaluation = int(checkpoint["since_evaluation"])
            self._last_loop_residual = checkpoint["last_loop_residual"]
            given = checkpoint["given"]
            self._given = None if given is None else GivenReference(**given)
            self._confidence_now = np.array(checkpoint["estimator_confidence"], dtype=float)
            self._confidence_steps = None
            self.controller.set_state(checkpoint["controller"])
            if (checkpoint["supervisor"] is None) != (self.supervisor is None):
                raise ResultsError("the checkpoint's supervisor does not match the spec's")
            if self.supervisor is not None:
                self.supervisor.set_state(checkpoint["supervisor"])
            if self.faults is not None and checkpoint["faults"] is not None:
                self.faults.set_state(checkpoint["faults"])
            self.sensor.set_state(checkpoint.get("sensor_unit") or {})
            if self.estimator is not None:
                if checkpoint.get("estimator") is None:
                    raise CheckpointError("the checkpoint has no estimator state for this spec's")
                self.estimator.set_state(checkpoint["estimator"])
        except StewartPinError as failure:
            raise CheckpointError(f"the checkpoint cannot be restored: {failure}") from None
        except (KeyError, TypeError, ValueError, AttributeError, IndexError) as failure:
            raise CheckpointError(
                f"the checkpoint cannot be restored: {type(failure).__name__}: {failure}"
            ) from None
        return pose, xi, hyd, u

    # ------------------------------------------------------------------ faults
    def _next_shift_time(self) -> float:
        """When the next load shift not yet applied happens (inf: none)."""
        if not self.faults:
            return math.inf
        return self.faults.next_shift_time()

    def _set_payload(self, payload) -> None:
        self.payload = payload
        self.plant_model = StewartModel(self.spec.platform.with_payload(payload))
        self.dynamics = StewartDynamics(self.plant_model)
        self._loop_data = self.plant_model.create_data()
        # the mechanism terms jump: evaluated at the next step, no extrapolation across it
        self._mechanism[MECH_VALID] = 0.0

    def _apply_payload(self, time_now: float, events: list) -> None:
        payload = self.faults.payload_changes(time_now, self.payload)
        if payload is not None:
            self._set_payload(payload)
            events.append({
                "time": float(time_now), "kind": "payload_changed", "source": "faults",
                "detail": f"payload now {payload.mass:g} kg, centre of mass "
                          f"{np.asarray(payload.com_in_platform).tolist()} m",
            })  # fmt: skip
        self._next_shift = self._next_shift_time()

    def _supply_at(self, time_now: float) -> None:
        self._supply_at_pressure(self.faults.supply_pressure(time_now))

    def _supply_at_pressure(self, pressure: float) -> None:
        """The valves see the supply ``pressure`` [Pa] from this step on."""
        if pressure != self._hyd_constants[HYD_SUPPLY]:
            constants = self._hyd_constants_nominal.copy()
            constants[HYD_SUPPLY] = pressure
            self._hyd_constants = constants
            self._supply = float(pressure)

    def _ship_at(self, ship, j) -> ShipState:
        """The true ship state of sample ``j`` of the block (checked finite with the block)."""
        return ShipState.from_arrays_checked(
            ship.rotation[j], ship.position[j], ship.twist[j], ship.acceleration[j]
        )

    def _reading(self, time_now: float, ship, j):
        """The healthy sensor: ``measure(t) -> (ship state, stamp)``."""
        motion = self.motion

        def measure(t: float):
            if self._perfect:
                state = self._ship_at(ship, j) if t == time_now else motion.state(t)
                return state, t
            return self._sensor_output(t)

        return measure

    def _sensor_output(self, t: float) -> tuple[ShipState, float]:
        """The (imperfect) sensor's output at ``t`` and its stamp. The output depends on
        ``t`` only through the sample it shows (instant and noise key): it is measured once
        per sample, and held between (a 200 Hz sensor is read five times per sample at 1 kHz)."""
        stamp, key = self.sensor.sample_instant(t)
        if key != self._sensor_key:
            self._sensor_state = self.sensor.measure(t, self.motion)
            self._sensor_key = key
        return self._sensor_state, stamp

    def _readings_ahead(self, block: int, times: np.ndarray, ship, samples) -> None:
        """The readings of the block's controller samples (the sensor's ``samples``, through
        the sensor faults (:meth:`_faulty_readings`) and the estimator's
        :meth:`~stewart_pin.estimation.ShipMotionEstimator.readings_block` when there is one)
        and their references, a block ahead: the sensor, its faults, the estimator and the
        reference do not depend on the plant, so the estimator sees the same readings, flags
        and stamps at the same times as one sample at a time, and its state and the faults'
        memory at the next block's start (where checkpoints are written) are the same. Kept:
        ``self._measured_block``, the arrays ``(rotations, positions, twists, accelerations,
        stamps, valid)`` of the block's steps (at a controller sample its reading: the
        estimate, ``valid``, or the raw sample the estimator rejected, or a sample a sensor
        fault acts on: not valid, left to the general composition, which takes this reading;
        elsewhere the true state, stamp NaN), ``self._readings`` the readings per step (built
        when read) and ``self._references``."""
        estimator = self.estimator
        n = len(times)
        controller = np.arange((-block) % self.substeps, len(samples.stamps), self.substeps)
        given = ShipSamples(*(array[controller] for array in samples))
        fresh = faulty = None
        if self.faults is not None:
            if not self.faults.sensor_faults_read_ahead() or (
                estimator is not None and self.faults.acts_on_sensor
                and not _takes_fresh(estimator)
            ):  # fmt: skip
                # (a plugin's sensor fault, or a plugin estimator's block without the flags
                # a fault's readings need: the block's readings one sample at a time)
                return
            faulted = self._faulty_readings(times, controller, given)
            if faulted is None:  # (a reading the arrays cannot hold: one sample at a time)
                return
            given, fresh, faulty = faulted
        if estimator is not None:
            estimator.block_confidence = None  # (a block that sets none leaves none)
        if estimator is None:
            estimated = given
        elif fresh is None or fresh.all():  # (the two-argument form a plugin may have)
            estimated = estimator.readings_block(times[controller], given)
        else:
            estimated = estimator.readings_block(times[controller], given, fresh)
        gains = None if estimator is None else getattr(estimator, "block_confidence", None)
        if estimator is not None and self._has_gate() and (
            gains is None or np.shape(gains) != (controller.size, 6)
        ):
            raise EstimatorError(
                f"{type(estimator).__name__}.readings_block left block_confidence "
                f"{None if gains is None else np.shape(gains)}: an estimator with a confidence "
                f"gate must give its gains after each of the block's {controller.size} "
                "samples, (m, 6) (ShipMotionEstimator.readings_block does)"
            )
        if gains is not None:  # (per step: the last controller sample's, at or before it)
            last = np.searchsorted(controller, np.arange(n), side="right")
            self._confidence_steps = np.vstack([self._confidence_now[None], gains])[last]
        rotations, positions = ship.rotation.copy(), ship.position.copy()
        twists, accelerations = ship.twist.copy(), ship.acceleration.copy()
        stamps, valid = np.full(n, np.nan), np.zeros(n, dtype=bool)
        # (a rejected reading's raw sample too: the supervisor may pass a finite one on, and
        # its reference is then this one)
        rotations[controller], positions[controller] = estimated.rotations, estimated.positions
        twists[controller], accelerations[controller] = estimated.twists, estimated.accelerations
        stamps[controller], valid[controller] = estimated.stamps, ~estimated.nan
        if faulty is not None:
            valid[controller[faulty]] = False
        self._readings = _BlockReadings(controller, estimated, estimator is not None, n, fresh,
                                        faulty)  # fmt: skip
        self._references = self.reference.block(rotations, positions, twists, accelerations)
        # the compiled loop's view of the readings (see _compiled_law)
        self._measured_block = MeasuredShip(rotations, positions, twists, accelerations,
                                            stamps, valid, np.zeros(n, dtype=np.int64))  # fmt: skip

    def _faulty_readings(self, times: np.ndarray, controller: np.ndarray, healthy: ShipSamples):
        """The block's controller samples ``controller`` (their ``healthy`` readings, from the
        block's sensor samples) through the faults, in order, as the general composition
        calls :meth:`.FaultInjector.sensor` one sample at a time: a sensor fault's reading (a
        dropout's held one, a freeze's, NaN, an older sample) is written over the sample's
        row, with its stamp and its ``nan`` flag (the fault's: the estimator judges the
        values itself, as one sample at a time); a healthy reading passes unchanged, and the
        last of each run of them is remembered (:meth:`.FaultInjector.remember_reading`: what
        the injector keeps of a healthy reading, each overwriting the one before), before the
        next fault's sample and at the block's end. ``measure(t)`` of a fault is the sensor
        at ``t``: the block's sample at the sample's own time, else the sensor's output
        (:meth:`_sensor_output`, as the general composition's). Returns ``(readings, fresh,
        faulty)`` (the two (m,) flags: a new message arrived, a sensor fault acted), or None,
        the faults' state as before, when a fault's reading is not a ship state (then each
        sample calls the faults itself)."""
        faults = self.faults
        states = self._sensor_block[0]
        m = len(controller)
        fresh, faulty = np.ones(m, dtype=bool), np.zeros(m, dtype=bool)
        if faults.acts_on_sensor:
            faulty[:] = [faults.sensor_fault_at(t) for t in times[controller].tolist()]
        if not faulty.any():
            if m:
                faults.remember_reading(states[int(controller[-1])], float(healthy.stamps[-1]))
            return healthy, fresh, faulty
        before = faults.get_state()
        readings = ShipSamples(*(np.array(array) for array in healthy))
        for i in np.flatnonzero(faulty).tolist():
            j = int(controller[i])
            t, state, stamp = float(times[j]), states[j], float(healthy.stamps[i])
            if i > 0 and not faulty[i - 1]:  # (the healthy reading before, remembered)
                faults.remember_reading(states[int(controller[i - 1])],
                                        float(healthy.stamps[i - 1]))  # fmt: skip

            def measure(at: float, t=t, s=state, k=stamp):
                return (s, k) if at == t else self._sensor_output(at)

            reading = faults.sensor(t, measure)
            ship = reading.ship
            if not isinstance(ship, ShipState):
                faults.set_state(before)
                return None
            fresh[i] = bool(reading.fresh)
            rotation, position, twist, acceleration = ship.arrays()
            readings.rotations[i], readings.positions[i] = rotation, position
            readings.twists[i], readings.accelerations[i] = twist, acceleration
            readings.stamps[i], readings.nan[i] = reading.stamp, bool(reading.nan)
        if not faulty[-1]:
            faults.remember_reading(states[int(controller[-1])], float(healthy.stamps[-1]))
        return readings, fresh, faulty

    def _control(
        self, time_now: float, rotation: np.ndarray, translation: np.ndarray, hyd: np.ndarray,
        ship, j, events=None,
    ) -> np.ndarray:  # fmt: skip
        """One controller sample: measure, build the reference, step the controller; with
        faults and a supervisor (see the module docstring). Returns the command sent (the
        valves get ``self._u_valve``)."""
        faults, supervisor = self.faults, self.supervisor
        lengths, pressures, currents = measurement_arrays(
            self._base, self._top, rotation, translation, hyd
        )
        references = self._references
        ahead = references.at(j) if references is not None else None  # (true state's, ahead)
        estimator = self.estimator
        readings = self._readings
        if readings is not None and readings[j] is not None:
            # the block's reading (estimated) and its reference, computed ahead
            # (a sample a sensor fault acts on: the supervisor's full checks, as with a
            # perfect sensor)
            reading, estimator = readings[j], None
            measured = reading.ship
            if (
                supervisor is not None and measured is not None and not readings.faulty(j)
                and supervisor.quiet_sample(
                    time_now, measured, lengths, pressures, self._supply, ahead,
                    self.controller_period, stamp=reading.stamp,
                )
            ):  # fmt: skip
                measurement = Measurement.of(time_now, lengths, pressures, measured,
                                             self._supply, currents)  # fmt: skip
                return self._command(time_now, measurement, ahead, hyd, events)
        elif faults is not None:
            if ahead is not None and faults.sensor_fault_at(time_now):
                ahead = None  # (the reference ahead is the true state's, not this reading's)
            reading = faults.sensor(time_now, self._reading(time_now, ship, j))
        elif self._perfect:
            true_ship = self._ship_at(ship, j)
            if ahead is not None and supervisor is not None and self.block_ahead:
                # the common sample: the true state read on time, its reference computed
                # ahead, and nothing for the supervisor to do (else: the full path below)
                if supervisor.quiet_sample(
                    time_now, true_ship, lengths, pressures, self._supply, ahead,
                    self.controller_period,
                ):  # fmt: skip
                    measurement = Measurement.of(time_now, lengths, pressures, true_ship,
                                                 self._supply, currents)  # fmt: skip
                    return self._command(time_now, measurement, ahead, hyd, events)
            reading = SensorReading(true_ship, time_now)
        elif self._sensor_block is not None:
            states, stamps = self._sensor_block
            reading = SensorReading(states[j], float(stamps[j]))
        else:
            reading = SensorReading(*self._sensor_output(time_now))
        if estimator is not None:
            # the estimate replaces the raw reading (a non-finite sample goes on flagged,
            # for the supervisor, and never into the estimator's state)
            reading = estimator.reading(time_now, reading)
            confidence = getattr(estimator, "confidence", None)
            if confidence is not None:
                self._confidence_now = np.array(confidence, dtype=float)
        if supervisor is not None:
            measured_ship = supervisor.reading(time_now, reading)
        else:
            measured_ship = reading.ship if reading.ship is not None else ShipState()
        measurement = Measurement(
            time_now, lengths, pressures, measured_ship, self._supply, valve_currents=currents
        )
        if ahead is not None and measured_ship is reading.ship:
            reference = ahead
        else:
            reference = self.reference(measured_ship)
        if supervisor is not None:
            reference = supervisor.reference(
                time_now, measurement, reference, self.controller_period
            )
        return self._command(time_now, measurement, reference, hyd, events)

    def _command(self, time_now, measurement, reference, hyd, events) -> np.ndarray:
        """The controller's step on a sample, then the command faults and guard; returns the
        command sent (the valves get ``self._u_valve``)."""
        faults, supervisor = self.faults, self.supervisor
        self._given = (reference, measurement.ship)
        u = self.controller.step(measurement, reference, self.controller_period)
        if type(u) is not np.ndarray or u.dtype is not _FLOAT and u.dtype != _FLOAT:
            u = np.asarray(u, dtype=float)
        if u.shape != (6,) or not finite_vector(u):
            raise SimulationDivergedError(
                f"the controller returned {u.tolist()} (expected six finite currents in mA)",
                time_now,
            )
        if faults is not None:
            u = faults.command(time_now, u)
        if supervisor is not None:
            u = supervisor.command(time_now, u, measurement)
        self._u_valve = (
            faults.valve(time_now, u, hyd, self.hydraulics.spool, self.hydraulics.spool_rate)
            if faults is not None
            else u
        )
        if events is not None:
            if faults is not None:
                events.extend(faults.events(time_now))
            if supervisor is not None and supervisor.events:
                events.extend(supervisor.pop_events())
        return u

    def _sample(
        self, time_now, rotation, translation, hyd, u, ship, j, ship_q, lengths, rates, force,
        loop: bool,
    ) -> dict[str, Any]:  # fmt: skip
        """One output sample of the state at the start of the step just taken (the pose
        figures in one compiled pass, :func:`~stewart_pin.simulation._step.sample_row`)."""
        row = sample_row(
            self._base, self._top, ship.rotation[j], ship.position[j], rotation,
            translation, self._rotation_wp, self._position_wp, self._rotation_neutral,
            self._neutral_translation, hyd, u, self._imax,
        )  # fmt: skip
        if loop or self._last_loop_residual is None:
            pose = pin.SE3(rotation, translation)
            q = self.plant_model.tree_map_raw(pose, _ZERO6, ship_q).q
            position_residual, _, _ = self.plant_model.loop_residuals(self._loop_data, q)
            self._last_loop_residual = float(np.abs(position_residual).max())
        ship_pose = np.empty(6)
        ship_pose[:3] = ship.position[j]
        ship_pose[3:] = ship.rpy[j]
        sensing, tracking, legs_given, ship_used = self._split(
            ship, j, rotation, translation, row
        )
        return {
            "time": time_now,
            "ship_pose": ship_pose,
            "residual": row[SAMPLE_RESIDUAL : SAMPLE_RESIDUAL + 6],
            "ship_at_platform": row[SAMPLE_SHIP_AT_PLATFORM : SAMPLE_SHIP_AT_PLATFORM + 6],
            "platform_pose_in_ship": row[SAMPLE_POSE_IN_SHIP : SAMPLE_POSE_IN_SHIP + 6],
            "leg_lengths": lengths,
            "leg_lengths_desired": row[SAMPLE_LEGS_DESIRED : SAMPLE_LEGS_DESIRED + 6],
            "leg_rates": rates,
            "currents": row[SAMPLE_CURRENTS : SAMPLE_CURRENTS + 6],
            "pressures": row[SAMPLE_PRESSURES : SAMPLE_PRESSURES + 12],
            "forces": force,
            "loop_residual": self._last_loop_residual,
            "mode": float(self.supervisor.mode) if self.supervisor is not None else 0.0,
            "residual_sensing": sensing,
            "residual_tracking": tracking,
            "leg_lengths_reference": legs_given,
            "ship_measured": ship_used,
            "estimator_confidence": (
                self._confidence_now if self._confidence_steps is None
                else self._confidence_steps[j]
            ).copy(),
        }

    def _split(self, ship, j, rotation, translation, row):
        """The residual split at an output sample: the *sensing* part (the platform where the
        reference it was given would put it, ``X_ws X_sp_given``, against where it should stay)
        and the *tracking* part (the platform against that pose), both as position differences
        in world axes and roll, pitch, yaw of ``R_ref^T R``; the reference's leg lengths; the
        ship pose the reference was built from (x, y, z, roll, pitch, yaw). One compiled pass
        (:func:`~stewart_pin.simulation._step.split_row`)."""
        given = self._given_arrays()
        if given is None:  # (no controller sample yet: the true reference)
            legs = row[SAMPLE_LEGS_DESIRED : SAMPLE_LEGS_DESIRED + 6].copy()
            ship_used = np.concatenate([ship.position[j], ship.rpy[j]])
            return np.zeros(6), row[SAMPLE_RESIDUAL : SAMPLE_RESIDUAL + 6].copy(), legs, ship_used
        split = split_row(
            ship.rotation[j], ship.position[j], given.rotation_platform_to_ship,
            given.translation_platform_in_ship, rotation, translation, self._rotation_wp,
            self._position_wp, given.rotation_ship_to_world, given.translation_ship_in_world,
        )  # fmt: skip
        return (
            split[SPLIT_SENSING : SPLIT_SENSING + 6],
            split[SPLIT_TRACKING : SPLIT_TRACKING + 6],
            np.array(given.leg_lengths, dtype=float),
            split[SPLIT_SHIP_USED : SPLIT_SHIP_USED + 6],
        )

    def _given_arrays(self) -> GivenReference | None:
        """:attr:`_given` as arrays (None: no controller sample yet)."""
        given = self._given
        if given is None or isinstance(given, GivenReference):
            return given
        reference, measured = given
        rotation, translation, _, _ = reference.platform.arrays()
        rotation_ship, translation_ship, _, _ = measured.arrays()
        return GivenReference(
            rotation, translation, np.asarray(reference.leg_lengths, dtype=float),
            rotation_ship, translation_ship,
        )  # fmt: skip

    def _check(
        self, time_now: float, translation: np.ndarray, xi: np.ndarray, hyd: np.ndarray
    ) -> None:
        """Divergence: non-finite state, a runaway twist, or the platform far from neutral
        (``translation``: the platform's in the ship [m])."""
        code = state_check(
            xi, hyd, translation, self._neutral_translation, _TWIST_BOUND, _OFFSET_BOUND
        )
        if code == StepStatus.SOUND:
            return
        if code == StepStatus.NON_FINITE:
            raise SimulationDivergedError(
                "the state became non-finite (step too large for the plant, or a bad command)",
                time_now,
                {"xi": xi.tolist()},
            )
        if code == StepStatus.TWIST_ABOVE_BOUND:
            raise SimulationDivergedError(
                f"the platform's twist reached {np.abs(xi).max():.3g} (bound 20 m/s, rad/s)",
                time_now,
                {"xi": xi.tolist()},
            )
        offset = np.abs(translation - self._neutral_translation).max()
        raise SimulationDivergedError(
            f"the platform moved {offset:.3g} m from neutral (bound 1 m)",
            time_now,
            {"translation": translation.tolist()},
        )


def _plannable(supervisor) -> bool:
    """Whether the compiled loop may run ``supervisor``'s samples from a plan (a supervisor
    object without the plan's protocol: never)."""
    plannable = getattr(supervisor, "plannable", None)
    return plannable is not None and bool(plannable())


def _unsupervised_quiet() -> SupervisorQuiet:
    """The compiled loop's stand-in for the supervisor's bundle in a run without one (the
    kernels skip its checks; what they write in it is dropped, but the last sample's index)."""
    six = np.zeros(6)
    scalars = np.zeros(Q_SIZE)
    scalars[Q_LAST_SAMPLE] = -1.0
    return SupervisorQuiet(
        np.zeros(24), np.zeros(24), six, np.full(6, math.nan), np.full(6, math.nan),
        six.copy(), six.copy(), six.copy(), six.copy(), np.zeros(6, dtype=bool),
        np.zeros(6, dtype=bool), scalars, *(0.0,) * 17,
    )  # fmt: skip


def _blas_limited(threads: int | None):
    """A context limiting the BLAS/OpenMP pools to ``threads`` (None: a no-op context)."""
    if threads is None:
        return contextlib.nullcontext()
    from threadpoolctl import threadpool_limits

    return threadpool_limits(limits=threads)


class _KeptSeries:
    """One output series kept in memory: values appended one at a time (a general step's
    sample) and blocks of rows (the compiled loop's), joined once at the run's end. A block's
    rows are copied as one array, not kept as a view per row (a thousand rows of fourteen
    series cost 1-2 ms of views a block, on a loop of about 60 ms a block)."""

    __slots__ = ("_count", "_parts", "_values")

    def __init__(self) -> None:
        self._parts: list[np.ndarray] = []  # joined blocks, in order
        self._values: list = []  # the values appended since the last block
        self._count = 0

    def append(self, value) -> None:
        """One sample's value (a float, or a row of the series' width; kept as given)."""
        self._values.append(value)
        self._count += 1

    def extend_rows(self, rows: np.ndarray) -> None:
        """A block of samples (first axis: the samples), copied."""
        self._join_values()
        self._parts.append(np.array(rows, dtype=float))
        self._count += rows.shape[0]

    def _join_values(self) -> None:
        if self._values:
            self._parts.append(np.asarray(self._values, dtype=float))
            self._values = []

    def __len__(self) -> int:
        return self._count

    def __array__(self, dtype=None, copy=None) -> np.ndarray:
        """The samples as one float array (shape (n,) or (n, width); (0,) when empty)."""
        self._join_values()
        if not self._parts:
            return np.zeros(0, dtype=dtype or float)
        if len(self._parts) > 1:
            self._parts = [np.concatenate(self._parts)]
        joined = self._parts[0]
        if dtype is not None:
            return joined.astype(dtype, copy=bool(copy))
        return joined.copy() if copy else joined

    def __getitem__(self, index):
        return np.asarray(self)[index]


class _SampleStates:
    """The ship states of a block of sensor samples (:class:`~stewart_pin.states.ShipSamples`,
    finite), built when read: ``states[j]``."""

    def __init__(self, samples: ShipSamples) -> None:
        self._samples = samples

    def __getitem__(self, j: int) -> ShipState:
        return self._samples.state(j)

    def __len__(self) -> int:
        return len(self._samples.stamps)


class _BlockReadings(dict):
    """The readings of a block's steps (None but at the controller samples ``controller``),
    from the estimated (or raw) ``samples`` of those samples and their (m,) flags ``fresh``
    (a new message arrived) and ``faulty`` (a sensor fault acted; None: none did):
    ``readings[j]``, each built once, when first read (a dict: a reading read again is a
    plain lookup); :meth:`faulty` says whether a sensor fault acted on step ``j``'s."""

    def __init__(
        self, controller: np.ndarray, samples: ShipSamples, estimated: bool, n: int,
        fresh: np.ndarray | None = None, faulty: np.ndarray | None = None,
    ) -> None:  # fmt: skip
        super().__init__()
        self._row = np.full(n, -1, dtype=np.int64)
        self._row[controller] = np.arange(len(controller))
        self._samples, self._estimated = samples, estimated
        self._fresh = fresh
        self._faulty = faulty if faulty is not None and faulty.any() else None

    def faulty(self, j: int) -> bool:
        """Whether a sensor fault acted on the reading of step ``j``."""
        return self._faulty is not None and self._row[j] >= 0 and self._faulty[self._row[j]]

    def __missing__(self, j: int):
        i = int(self._row[j])
        reading = None
        if i >= 0:
            samples = self._samples
            ship, stamp, nan = samples.state(i), float(samples.stamps[i]), bool(samples.nan[i])
            fresh = True if self._fresh is None else bool(self._fresh[i])
            reading = (EstimatedReading if self._estimated else SensorReading)(
                ship, stamp, fresh, nan
            )
        self[j] = reading
        return reading


def _can_checkpoint(controller: Any) -> bool:
    return callable(getattr(controller, "get_state", None)) and callable(
        getattr(controller, "set_state", None)
    )


def _takes_fresh(estimator) -> bool:
    """Whether ``estimator.readings_block`` takes the readings' ``fresh`` flags (the third
    argument of :meth:`~stewart_pin.estimation.ShipMotionEstimator.readings_block`; a plugin
    may override it in the two-argument form of before)."""
    try:
        parameters = inspect.signature(estimator.readings_block).parameters.values()
    except (TypeError, ValueError):  # (no signature to read: assume the old form)
        return False
    kinds = [parameter.kind for parameter in parameters]
    return inspect.Parameter.VAR_POSITIONAL in kinds or "fresh" in {
        parameter.name for parameter in parameters
    } or sum(kind in (inspect.Parameter.POSITIONAL_ONLY, inspect.Parameter.POSITIONAL_OR_KEYWORD)
             for kind in kinds) >= 3  # fmt: skip


def _first_non_finite(ship) -> int:
    """The index of the first sample of a ship-motion block holding NaN or infinity (-1:
    none)."""
    bad = ~(
        np.isfinite(ship.rotation).all(axis=(1, 2))
        & np.isfinite(ship.position).all(axis=1)
        & np.isfinite(ship.twist).all(axis=1)
        & np.isfinite(ship.acceleration).all(axis=1)
    )
    return int(np.argmax(bad)) if bad.any() else -1


def _raise_non_finite(ship, k: int, time_now: float) -> None:
    raise NonFiniteError(
        f"the ship motion holds a non-finite value at t = {time_now:.6g} s: position "
        f"{ship.position[k].tolist()}, rotation {ship.rotation[k].tolist()}, twist "
        f"{ship.twist[k].tolist()}, acceleration {ship.acceleration[k].tolist()}"
    )


def _quaternions(rotations: np.ndarray) -> np.ndarray:
    """(n, 4) quaternions (x, y, z, w) of (n, 3, 3) rotation matrices."""
    return quaternions_xyzw(np.ascontiguousarray(rotations, dtype=float))
