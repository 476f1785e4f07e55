"""Plots of a run (matplotlib, PNG): residual motion, leg errors, valve currents, pressures."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .._atomic import atomic_path
from .metrics import DOF_NAMES, DOF_UNITS

__all__ = ["plot_results"]


def plot_results(
    series: dict[str, np.ndarray], directory: str | Path, title: str = ""
) -> list[Path]:
    """Write ``residual.png`` (with an imperfect sensor, its sensing and tracking parts too),
    ``leg_errors.png``, ``currents.png``, ``pressures.png``."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    time = series["time"]
    written = []

    def save(fig, name):
        path = directory / name
        with atomic_path(path) as tmp:
            fig.savefig(tmp, format="png", dpi=110)
        plt.close(fig)
        written.append(path)

    residual = np.array(series["residual"], dtype=float)
    residual[:, :3] *= 1e3
    residual[:, 3:] = np.degrees(residual[:, 3:])
    split = "residual_sensing" in series and np.any(series["residual_sensing"])
    fig, axes = plt.subplots(2, 3, figsize=(12, 6), sharex=True)
    for k, ax in enumerate(axes.flat):
        ax.plot(time, residual[:, k], lw=0.8, label="residual")
        if split:  # an imperfect sensor: the residual's two parts
            scale = 1e3 if k < 3 else np.degrees(1.0)
            ax.plot(time, series["residual_sensing"][:, k] * scale, lw=0.6, label="sensing part")
            ax.plot(time, series["residual_tracking"][:, k] * scale, lw=0.6, label="tracking part")
        ax.set_title(f"{DOF_NAMES[k]} [{DOF_UNITS[k]}]")
        ax.grid(alpha=0.3)
    if split:
        axes.flat[0].legend(fontsize=7)
    for ax in axes[1]:
        ax.set_xlabel("time [s]")
    fig.suptitle(f"{title}: residual motion of the platform in the inertial frame")
    fig.tight_layout()
    save(fig, "residual.png")

    errors = (series["leg_lengths"] - series["leg_lengths_desired"]) * 1e3
    fig, ax = plt.subplots(figsize=(10, 4))
    for k in range(6):
        ax.plot(time, errors[:, k], lw=0.8, label=f"leg {k + 1}")
    ax.set(xlabel="time [s]", ylabel="tracking error [mm]", title=f"{title}: leg tracking errors")
    ax.legend(ncol=6, fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    save(fig, "leg_errors.png")

    fig, ax = plt.subplots(figsize=(10, 4))
    for k in range(6):
        ax.plot(time, series["currents"][:, k], lw=0.8, label=f"leg {k + 1}")
    ax.set(xlabel="time [s]", ylabel="valve current [mA]", title=f"{title}: valve commands")
    ax.legend(ncol=6, fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    save(fig, "currents.png")

    pressures = series["pressures"] / 1e6
    fig, axes = plt.subplots(1, 2, figsize=(12, 4), sharey=True)
    for k in range(6):
        axes[0].plot(time, pressures[:, k], lw=0.8, label=f"leg {k + 1}")
        axes[1].plot(time, pressures[:, 6 + k], lw=0.8)
    axes[0].set(xlabel="time [s]", ylabel="pressure [MPa]", title="cap side P1")
    axes[1].set(xlabel="time [s]", title="rod side P2")
    axes[0].legend(ncol=3, fontsize=8)
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.suptitle(f"{title}: chamber pressures")
    fig.tight_layout()
    save(fig, "pressures.png")
    return written
