"""The URDF: generated from the parameters, committed, shipped in the wheel (issue 2)."""

from __future__ import annotations

import os
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from stewart_helpers import REPO_ROOT

from stewart_pin.params import PayloadParams, PlatformParams
from stewart_pin.urdf import default_urdf_path, generate_urdf


def test_committed_urdf_equals_generated():
    expected = generate_urdf(PlatformParams.paper())
    assert (REPO_ROOT / "urdf" / "stewart_paper.urdf").read_text() == expected, (
        "urdf/stewart_paper.urdf is stale: run `stewart-pin urdf` to regenerate it"
    )
    assert default_urdf_path().read_text() == expected


def test_urdf_loads_with_the_tree_described():
    model = pin.buildModelFromUrdf(
        str(default_urdf_path()), pin.JointModelFreeFlyer(), "ship_joint"
    )
    assert (model.nq, model.nv) == (32, 30)
    names = list(model.names)
    assert names[1] == "ship_joint" and names[-1] == "platform_joint"
    for k in range(1, 7):
        for part in ("universal_x", "universal_y", "prismatic"):
            assert f"leg{k}_{part}" in names
        assert model.existFrame(f"leg{k}_rod_tip") and model.existFrame(f"platform_hinge{k}")
    # the masses come from the parameters
    legs = PlatformParams.paper().legs
    assert model.inertias[model.getJointId("leg1_universal_y")].mass == legs.barrel_mass
    assert model.inertias[model.getJointId("leg1_prismatic")].mass == legs.rod_mass
    assert model.inertias[model.getJointId("platform_joint")].mass == 16000.0
    total = sum(inertia.mass for inertia in model.inertias)
    assert total == pytest.approx(16000.0 + 6 * 60.0)


def test_urdf_follows_the_parameters():
    text = generate_urdf(PlatformParams.paper().with_payload(PayloadParams.paper_plant()))
    model = pin.buildModelFromXML(text, pin.JointModelFreeFlyer())
    assert model.inertias[model.getJointId("platform_joint")].mass == 21000.0
    np.testing.assert_allclose(
        model.inertias[model.getJointId("platform_joint")].lever, [0, 0, -0.35]
    )


@pytest.mark.skipif(os.environ.get("STEWART_PIN_SKIP_WHEEL") == "1", reason="opted out")
def test_urdf_is_found_after_a_wheel_install(tmp_path):
    """Build a wheel, install it into a fresh directory, and load the URDF from there."""
    wheel_dir = tmp_path / "wheel"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "--no-build-isolation",
            "-q",
            "-w",
            str(wheel_dir),
            str(REPO_ROOT),
        ],
        check=True,
    )
    (wheel,) = wheel_dir.glob("stewart_pin-*.whl")
    with zipfile.ZipFile(wheel) as archive:
        assert "stewart_pin/data/stewart_paper.urdf" in archive.namelist()
    target = tmp_path / "site"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "--no-deps",
            "-q",
            "--target",
            str(target),
            str(wheel),
        ],
        check=True,
    )
    code = (
        "import stewart_pin.urdf as u, pinocchio as pin;"
        "p = u.default_urdf_path(); assert 'site' in str(p), p;"
        "m = pin.buildModelFromUrdf(str(p)); print(m.nq)"
    )
    env = dict(os.environ, PYTHONPATH=str(target))
    out = subprocess.run(
        [sys.executable, "-c", code],
        check=True,
        capture_output=True,
        text=True,
        env=env,
        cwd=tmp_path,
    )
    assert out.stdout.strip() == "25"  # fixed base: 6 legs x 3 + platform free flyer 7
    assert Path(target / "stewart_pin" / "data" / "stewart_paper.urdf").is_file()
