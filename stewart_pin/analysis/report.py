"""What ``stewart-pin analyse`` prints and writes: modes, margins, Bode plots, a JSON summary."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from .._atomic import atomic_path, atomic_write_text
from .closed_loop import ClosedLoopModel
from .margins import Margins, margins
from .modes import modes

__all__ = [
    "write_report",
]

_DOFS = ("x", "y", "z", "rx", "ry", "rz")
_SHIP = ("surge", "sway", "heave", "roll", "pitch", "yaw")


def _finite(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def summary(model: ClosedLoopModel, count: int = 8) -> dict:
    """The figures an engineer reads (JSON-ready): the least-damped modes, the margins."""
    mg: Margins = margins(model)
    return {
        "controller": model.controller_name,
        "friction": model.point.friction,
        "ship_coordinates": list(model.point.ship_coordinates),
        "stable": model.is_stable(),
        "modes": [
            {"name": m.name, "frequency_hz": m.frequency, "damping": m.damping,
             "pole": [m.pole.real, m.pole.imag], "pose_share": m.pose_share}
            for m in modes(model)[:count]
        ],  # fmt: skip
        "uniform_gain_range": [mg.gain_range[0], _finite(mg.gain_range[1])],
        "critical_frequency_hz": _finite(mg.critical_frequency),
        "disk_margin": {"alpha": mg.disk_margin, "gain": mg.disk_gain_margin,
                        "phase_deg": mg.disk_phase_margin},  # fmt: skip
        "legs": [
            {"gain_margin": _finite(leg.gain_margin), "phase_margin_deg": _finite(leg.phase_margin),
             "phase_crossover_hz": _finite(leg.phase_crossover),
             "gain_crossover_hz": _finite(leg.gain_crossover)}
            for leg in mg.legs
        ],  # fmt: skip
        "fixed_point_error": list(model.controller.fixed_point_error),
    }


def format_summary(data: dict) -> str:
    """The summary as the command line prints it."""
    lines = [
        f"{data['controller']} (friction: {data['friction']}): "
        f"{'stable' if data['stable'] else 'UNSTABLE'}",
        "  least-damped modes:   frequency [Hz]   damping   name",
    ]
    for m in data["modes"]:
        lines.append(f"    {m['frequency_hz']:18.3f} {m['damping']:10.4f}   {m['name']}")
    low, high = data["uniform_gain_range"]
    if data["stable"]:
        high_text = "none below 1000" if high is None else f"{high:.3g}"
        lines.append(
            f"  uniform gain range (all six commands x k): {low:.3g} < k < {high_text}"
            + (f", crossing at {data['critical_frequency_hz']:.2f} Hz"
               if data["critical_frequency_hz"] else "")  # fmt: skip
        )
        legs = [leg for leg in data["legs"] if leg["gain_margin"] is not None]
        if legs:
            gms = [leg["gain_margin"] for leg in legs]
            pms = [leg["phase_margin_deg"] for leg in legs if leg["phase_margin_deg"] is not None]
            pm_text = f", phase margin {min(pms):.3g}-{max(pms):.3g} deg" if pms else ""
            lines.append(f"  per leg (others closed): gain margin x{min(gms):.3g}-{max(gms):.3g}"
                         f"{pm_text}")  # fmt: skip
        d = data["disk_margin"]
        lines.append(f"  disk margin (balanced, multivariable): alpha {d['alpha']:.3g}, gain x"
                     f"{d['gain']:.3g}, phase {d['phase_deg']:.3g} deg")  # fmt: skip
    else:
        lines.append("  margins: none (the linear loop is unstable at this operating point)")
    return "\n".join(lines)


def write_bode(model: ClosedLoopModel, path: str | Path, omega=None) -> Path:
    """Bode plots of ship motion -> residual per DOF (the diagonal: surge -> x, ...)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if omega is None:
        omega = 2 * np.pi * np.logspace(-2, np.log10(0.45 / model.period), 300)
    H = model.ship_response(omega)
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    f = omega / (2 * np.pi)
    for k in range(6):
        h = H[:, k, k]
        axes[0].loglog(f, np.abs(h), label=f"{_SHIP[k]} -> {_DOFS[k]}")
        axes[1].semilogx(f, np.degrees(np.unwrap(np.angle(h))))
    axes[0].set_ylabel("|residual / ship motion|")
    axes[0].legend(fontsize=7, ncol=2)
    axes[1].set_ylabel("phase [deg]")
    axes[1].set_xlabel("frequency [Hz]")
    axes[0].set_title(f"{model.controller_name}: ship motion -> residual (linear, "
                      f"friction {model.point.friction})")  # fmt: skip
    for ax in axes:
        ax.grid(True, which="both", alpha=0.3)
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=110)
    plt.close(fig)
    return path


def write_report(models: list[ClosedLoopModel], directory: str | Path) -> str:
    """Writes ``analysis.json`` and ``bode-<controller>-<friction>.png`` into ``directory``;
    returns the printed text."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    data = [summary(m) for m in models]
    for model in models:
        write_bode(model, directory / f"bode-{model.controller_name}-{model.point.friction}.png")
    atomic_write_text(directory / "analysis.json", json.dumps(data, indent=2))
    return "\n\n".join(format_summary(d) for d in data)
