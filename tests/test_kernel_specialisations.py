"""A run compiles each kernel once: no second copy for another array layout or a constant.

numba compiles a kernel afresh, with all its callees inside it, for every distinct set of
argument types it is called with: a Fortran-ordered rotation (Pinocchio's) where another caller
passes a C-ordered one, or a constant (``True``, a module-level offset) where another passes a
variable, makes a second copy. Before issue 18's cold-start work a roll-sine run with the adaptive
robust controller compiled 138 functions, about a tenth of them such copies (4 s of its 28 s of
compiling). The rule new kernels follow (README, "Compiled kernels"): a kernel called from other
kernels gets C-ordered arrays (``np.ascontiguousarray`` at the entry kernel, once) and no
constant arguments.

The probe runs in a fresh interpreter (other tests call kernels with other types on purpose) on
an empty numba cache: a kernel loaded from the cache does not show the callees compiled inside
it, so only a cold compile shows their copies (on a warm cache the probe saw 23 kernels where a
cold one sees 73, and a constant flag's second copy went unseen). One probe serves both tests:
``runner.warm_up`` of the ideal run, the signatures every kernel of the library was compiled
for, then the same after a run with a motion sensor (about a minute of compiling, once).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

_PROBE = """
import json, sys
from numba.core.registry import CPUDispatcher
from stewart_pin import runner
from stewart_pin.simulation import paper_run_spec

def signatures():
    found = {}
    for name, module in list(sys.modules.items()):
        if not name.startswith(("stewart_pin", "controllers")):
            continue
        for attr, value in vars(module).items():
            if isinstance(value, CPUDispatcher) and value.py_func.__module__ == name:
                found[name + "." + attr] = [[str(t) for t in s] for s in value.signatures]
    return found

spec = paper_run_spec("roll-sine", sys.argv[1], 10.0)
runner.warm_up(spec)
ideal = signatures()
# a motion sensor (the MRU model and the Kalman estimator)
runner.warm_up(spec.replace(sensor={"preset": sys.argv[2]}))
print(json.dumps({"ideal": ideal, "sensor": signatures()}))
"""

# Kernels allowed a second signature, with the reason (none now: legs_kernel got F- and
# C-ordered rotations, reading_values a constant True from quiet_checks, _pose_error_into two
# constant offsets; their callers pass C-ordered rotations, a NaN previous reading and the
# offsets inside the callers, as the README's rules say).
_KNOWN: dict[str, int] = {}


@pytest.fixture(scope="module")
def compiled(tmp_path_factory) -> dict[str, dict[str, list[list[str]]]]:
    """The probe's signatures (``"ideal"``, then ``"sensor"``: after the second run too), on
    an empty numba cache of its own."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")])
    env["NUMBA_CACHE_DIR"] = str(tmp_path_factory.mktemp("numba-cache"))
    env.pop("STEWART_PIN_NUMBA_CACHE_DIR", None)
    out = subprocess.run(
        [sys.executable, "-c", _PROBE, "adaptive-robust", "mru-high-grade"],
        capture_output=True,
        text=True,
        check=True,
        cwd=ROOT,
        env=env,
        timeout=900,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def _copies(compiled: dict) -> dict:
    """The kernels compiled for more signatures than the one (or the known few) they need."""
    return {
        name: signatures
        for name, signatures in compiled.items()
        if len(signatures) > _KNOWN.get(name, 1)
    }


def test_an_adaptive_robust_run_compiles_every_kernel_once(compiled):
    compiled = compiled["ideal"]
    assert compiled["controllers._adaptive_robust_kernels.arc_step"], "the probe ran no ARC step"
    assert compiled["stewart_pin.simulation._step.plant_step"], "the probe ran no plant step"
    # the compiled loop (one kernel per mechanism interval) and its parts, once each
    assert compiled["controllers._adaptive_robust_kernels.arc_interval"], "no compiled loop"
    copies = _copies(compiled)
    assert not copies, f"kernels compiled more than once in one run: {copies}"
    total = sum(len(signatures) for signatures in compiled.values())
    # 73 of the library's own now, on an empty cache (numba's helpers come on top; the
    # compiled loop's one-site helpers are inlined and compile nothing of their own); the bound
    # leaves room for a few new kernels, so that a change that adds many (each costs 0.1-2 s
    # of the first run) is seen and stated (README, "Compiled kernels")
    assert total <= 80, f"{total} kernel compilations in one run"


def test_a_run_with_a_motion_sensor_compiles_every_kernel_once(compiled):
    """The realistic path: the MRU unit, the Kalman estimator and the ship states they build
    (a read-only array where others pass a writable one is another type too)."""
    compiled = compiled["sensor"]
    assert compiled["stewart_pin.ship._motion_kernels.ship_state_kernel"], "no ship state built"
    # (the knots ahead, the compiled loop on the estimator's readings)
    assert compiled["controllers._adaptive_robust_kernels.model_terms_knot_ahead"], "no knots"
    assert compiled["controllers._adaptive_robust_kernels.arc_interval"], "no compiled loop"
    assert compiled["stewart_pin.estimation._kalman_kernels.estimate_block"], "no block estimated"
    assert compiled["stewart_pin.ship._sensor_kernels.unit_block"], "no unit samples compiled"
    copies = _copies(compiled)
    assert not copies, f"kernels compiled more than once in one run: {copies}"
