"""Plots of one run (PNG): trajectory, path errors, sideslip, control effort.

Columns are found by variable name (guidance.x_e, vehicle.beta, ...), so a system whose
plant or autopilot is another FMU with the same connector names plots the same way; a plot
whose variables are missing is skipped.
"""
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..core.results import find_column  # noqa: E402


def _col(columns, variable, *preferred):
    name = find_column(columns, variable, preferred)
    return None if name is None else columns[name]


def plan_view(ax) -> None:
    """Axes of a horizontal trajectory in NED seen from above: east to the right, north up,
    one metre the same length on both."""
    ax.set_xlabel("y (east) [m]")
    ax.set_ylabel("x (north) [m]")
    ax.set_aspect("equal", adjustable="datalim")


def plot_trajectory(columns, ax) -> bool:
    x, y = _col(columns, "x", "vehicle"), _col(columns, "y", "vehicle")
    if x is None or y is None:
        return False
    xp, yp = _col(columns, "x_p", "guidance"), _col(columns, "y_p", "guidance")
    if xp is not None and yp is not None:
        ax.plot(yp, xp, "k--", lw=1, label="path (points visited by the path variable)")
    ax.plot(y, x, lw=1.5, label="vehicle")
    ax.plot(y[:1], x[:1], "go", label="start")
    plan_view(ax)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=3, fontsize=8)
    ax.set_title("Trajectory (NED, seen from above)")
    return True


def plot_errors(columns, axes) -> bool:
    t = columns["time"]
    found = False
    for ax, variable in zip(axes, ("x_e", "y_e")):
        e = _col(columns, variable, "guidance")
        if e is None:
            continue
        found = True
        ax.plot(t, e, lw=1)
        ax.axhline(0, color="k", lw=0.5)
        ax.set_ylabel(f"{variable} [m]")
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    axes[0].set_title("Along-track x_e and cross-track y_e errors")
    return found


def plot_sideslip(columns, ax) -> bool:
    t = columns["time"]
    beta, beta_hat = _col(columns, "beta", "vehicle"), _col(columns, "beta_hat", "guidance")
    if beta is None and beta_hat is None:
        return False
    if beta is not None:
        ax.plot(t, np.degrees(beta), lw=1, label="true sideslip beta")
    if beta_hat is not None:
        ax.plot(t, np.degrees(beta_hat), lw=1, label="estimate used in psi_d (beta_hat)")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("angle [deg]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title("Sideslip and its estimate")
    return True


def plot_control(columns, axes) -> bool:
    t = columns["time"]
    tau_n = _col(columns, "tau_N", "autopilot")
    if tau_n is None:
        return False
    axes[0].plot(t, tau_n, lw=1)
    axes[0].set_ylabel("tau_N [N.m]")
    axes[0].set_title("Yaw torque and propeller thrusts")
    axes[0].grid(True, alpha=0.3)
    for i in range(1, 7):
        thrust = _col(columns, f"thrust_{i}", "autopilot")
        if thrust is not None:
            axes[1].plot(t, thrust, lw=1, label=f"thrust_{i}")
    axes[1].set_ylabel("thrust [N]")
    axes[1].set_xlabel("time [s]")
    axes[1].grid(True, alpha=0.3)
    axes[1].legend(loc="best", fontsize=7, ncol=3)
    return True


def write_plots(columns: dict, folder: Path) -> list[Path]:
    """Write every plot the columns allow; return the files written."""
    folder = Path(folder)
    written = []
    if "time" not in columns or len(columns["time"]) < 2:
        return written
    specs = (
        ("trajectory.png", (1, 1), (6.5, 6), plot_trajectory),
        ("errors.png", (2, 1), (8, 5), plot_errors),
        ("sideslip.png", (1, 1), (8, 4), plot_sideslip),
        ("control.png", (2, 1), (8, 6), plot_control),
    )
    for filename, (rows, cols), size, draw in specs:
        fig, axes = plt.subplots(rows, cols, figsize=size, sharex=rows > 1, squeeze=False)
        axes = axes[:, 0]
        ok = draw(columns, axes[0] if rows == 1 else axes)
        if ok:
            fig.tight_layout()
            fig.savefig(folder / filename, dpi=110)
            written.append(folder / filename)
        plt.close(fig)
    return written
