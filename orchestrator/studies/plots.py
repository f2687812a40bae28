"""Plots of one run (PNG) and of several runs overlaid, as a marine engineer reads them.

    plot_trajectory(columns, ax)   the track against the path, with the vehicle's outline
                                   (heading) and the time every few seconds, start and end
    plot_errors(columns, axes)     along-track x_e and cross-track y_e (two axes)
    plot_tracking(columns, axes)   psi against psi_d, U against U_d, z against z_d, yaw rate r
                                   (four axes)
    plot_sideslip(columns, ax)     true sideslip beta against the estimate beta_hat
    plot_control(columns, axes, thrust_limits=None)   tau_N; the propeller thrusts that are
                                   not zero throughout, with their +-limit lines (two axes)
    overlay(runs, labels=None)     any list of runs on one trajectory and one y_e figure
    write_plots(columns, folder)   every plot the columns allow, as PNG files

`columns` is a Results (`orchestrator.simulate(...)`) or any mapping of component.variable to
arrays. Columns are found by variable name (guidance.x_e, vehicle.beta, ...), so a system whose
plant or autopilot is another FMU with the same connector names plots the same way; a plot
whose variables are missing is skipped (the function returns False).
"""
from pathlib import Path
from typing import NamedTuple

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..core import results  # noqa: E402
from ..core.results import find_column  # noqa: E402

THRUSTER_COUNT = 6   # the AUH's propellers thrust_1 .. thrust_6 (the connector contract)
HEADING_MARKS = 10   # vehicle outlines drawn along a track


def _col(columns, variable, *preferred):
    columns = getattr(columns, "columns", columns)
    name = find_column(columns, variable, preferred)
    return None if name is None else columns[name]


def plan_view(ax) -> None:
    """Axes of a horizontal trajectory in NED seen from above: east to the right, north up,
    one metre the same length on both."""
    ax.set_xlabel("y (east) [m]")
    ax.set_ylabel("x (north) [m]")
    ax.set_aspect("equal", adjustable="datalim")


def _mark_interval(duration_s: float) -> float:
    """A round time step [s] giving about HEADING_MARKS marks over `duration_s`."""
    raw = max(duration_s / HEADING_MARKS, 1e-9)
    magnitude = 10 ** np.floor(np.log10(raw))
    return float(min((m * magnitude for m in (1, 2, 5, 10) if m * magnitude >= raw)))


def _outline(north, east, psi, length):
    """The plan-view outline of the vehicle, a pointed hull `length` [m] long, at (north,
    east) heading psi [rad] (from north, clockwise): the corners as (east, north) arrays."""
    forward = np.array([[0.6, 0.0], [-0.4, 0.3], [-0.25, 0.0], [-0.4, -0.3]]) * length
    along, across = forward[:, 0], forward[:, 1]
    n = north + along * np.cos(psi) - across * np.sin(psi)
    e = east + along * np.sin(psi) + across * np.cos(psi)
    return e, n


def plot_trajectory(columns, ax, label="vehicle", marks=True) -> bool:
    x, y = _col(columns, "x", "vehicle"), _col(columns, "y", "vehicle")
    if x is None or y is None:
        return False
    xp, yp = _col(columns, "x_p", "guidance"), _col(columns, "y_p", "guidance")
    if xp is not None and yp is not None:
        ax.plot(yp, xp, "k--", lw=1, label="path (points visited by the path variable)")
    line, = ax.plot(y, x, lw=1.5, label=label)
    psi, t = _col(columns, "psi", "vehicle"), _col(columns, "time")
    if marks and psi is not None and t is not None and len(t) > 1:
        _heading_marks(ax, t, x, y, psi, line.get_color())
    ax.plot(y[:1], x[:1], "go", ms=7, label="start")
    ax.plot(y[-1:], x[-1:], "rs", ms=7, label="end")
    plan_view(ax)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=3, fontsize=8)
    ax.set_title("Trajectory (NED, seen from above): outline = heading")
    return True


def _heading_marks(ax, t, x, y, psi, color) -> None:
    """The vehicle's outline and the time every few seconds along the track."""
    step = _mark_interval(t[-1] - t[0])
    extent = max(np.ptp(x), np.ptp(y), 1.0)
    length = 0.05 * extent
    for mark in np.arange(t[0] + step, t[-1], step):
        i = int(np.searchsorted(t, mark))
        e, n = _outline(x[i], y[i], psi[i], length)
        ax.fill(e, n, facecolor=color, edgecolor="k", lw=0.5, alpha=0.8, gid="heading-mark")
        ax.annotate(f"{t[i]:g} s", (y[i], x[i]), xytext=(4, 4), textcoords="offset points",
                    fontsize=7, color="0.3")


def plot_errors(columns, axes) -> bool:
    t = _col(columns, "time")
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


def _heading_pair(columns):
    """psi unwrapped [deg], and psi_d [deg] on the same branch (psi + wrap(psi_d - psi))."""
    psi, psi_d = _col(columns, "psi", "vehicle"), _col(columns, "psi_d", "guidance")
    if psi is None:
        return None, None
    psi = np.unwrap(psi)
    if psi_d is not None:
        psi_d = psi + np.angle(np.exp(1j * (psi_d - psi)))
        psi_d = np.degrees(psi_d)
    return np.degrees(psi), psi_d


class Tracked(NamedTuple):
    """One panel of plot_tracking: a measured signal against its demand."""
    label: str
    actual: np.ndarray | None
    demand: np.ndarray | None


def plot_tracking(columns, axes) -> bool:
    """psi against psi_d, U against U_d, z against z_d (depth, down positive), yaw rate."""
    t = _col(columns, "time")
    psi, psi_d = _heading_pair(columns)
    r = _col(columns, "r", "vehicle")
    panels = (Tracked("heading [deg]", psi, psi_d),
              Tracked("speed U [m/s]", _col(columns, "U", "vehicle"),
                      _col(columns, "U_d", "guidance")),
              Tracked("depth z [m]", _col(columns, "z", "vehicle"),
                      _col(columns, "z_d", "guidance")),
              Tracked("yaw rate r [deg/s]", None if r is None else np.degrees(r), None))
    found = False
    for ax, panel in zip(axes, panels):
        if panel.actual is not None:
            ax.plot(t, panel.actual, lw=1.2, label="vehicle")
            found = True
        if panel.demand is not None:
            ax.plot(t, panel.demand, "--", lw=1, label="desired")
        ax.set_ylabel(panel.label, fontsize=8)
        ax.grid(True, alpha=0.3)
        if panel.actual is not None and panel.demand is not None:
            ax.legend(loc="best", fontsize=7)
    axes[2].invert_yaxis()   # depth: down is down
    axes[-1].set_xlabel("time [s]")
    axes[0].set_title("Tracking: heading, speed, depth and yaw rate")
    return found


def plot_sideslip(columns, ax) -> bool:
    t = _col(columns, "time")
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


def plot_control(columns, axes, thrust_limits=None) -> bool:
    """tau_N; then the thrusts that are not zero throughout (the others named in the title),
    with dotted lines at +-limit for each distinct limit in `thrust_limits` {thrust_i: N}."""
    t = _col(columns, "time")
    tau_n = _col(columns, "tau_N", "autopilot")
    if tau_n is None:
        return False
    axes[0].plot(t, tau_n, lw=1)
    axes[0].set_ylabel("tau_N [N.m]")
    axes[0].set_title("Yaw torque and propeller thrusts")
    axes[0].grid(True, alpha=0.3)
    idle = []
    for i in range(1, THRUSTER_COUNT + 1):
        thrust = _col(columns, f"thrust_{i}", "autopilot")
        if thrust is None:
            continue
        if not np.any(thrust):
            idle.append(f"thrust_{i}")
            continue
        axes[1].plot(t, thrust, lw=1, label=f"thrust_{i}")
    for limit in sorted(set((thrust_limits or {}).values())):
        for sign in (1, -1):
            axes[1].axhline(sign * limit, color="r", ls=":", lw=1, gid="thrust-limit",
                            label=f"limit +-{limit:g} N" if sign > 0 else None)
    if idle:
        axes[1].set_title(f"zero throughout: {', '.join(idle)}", fontsize=8)
    axes[1].set_ylabel("thrust [N]")
    axes[1].set_xlabel("time [s]")
    axes[1].grid(True, alpha=0.3)
    if axes[1].get_legend_handles_labels()[0]:
        axes[1].legend(loc="best", fontsize=7, ncol=3)
    return True


def thrust_limits(summary: dict) -> dict[str, float]:
    """thrust_i -> its limit [N] in the run: the autopilot's T_max_h (propellers 1, 2) and
    T_max_v (3 to 6) as the run set them (summary["parameters_in_effect"]); {} if unknown."""
    for values in summary.get("parameters_in_effect", {}).values():
        if "T_max_h" in values and "T_max_v" in values:
            return {f"thrust_{i}": float(values["T_max_h"] if i <= 2 else values["T_max_v"])
                    for i in range(1, THRUSTER_COUNT + 1)}
    return {}


def overlay(runs, labels=None, figsize=(12, 5.5)):
    """Any list of runs (Results, or column mappings) on one figure: trajectories, left, and
    cross-track errors, right. `labels` default to each run's overrides or set; returns the
    matplotlib Figure."""
    runs = list(runs)
    labels = list(labels) if labels is not None else [_run_label(run, i)
                                                      for i, run in enumerate(runs)]
    fig, (track, cross) = plt.subplots(1, 2, figsize=figsize)
    for index, (run, label) in enumerate(zip(runs, labels)):
        x, y = _col(run, "x", "vehicle"), _col(run, "y", "vehicle")
        if x is not None and y is not None:
            if index == 0:
                xp, yp = _col(run, "x_p", "guidance"), _col(run, "y_p", "guidance")
                if xp is not None and yp is not None:
                    track.plot(yp, xp, "k--", lw=1, label="path")
            track.plot(y, x, lw=1.2, label=label)
            track.plot(y[-1:], x[-1:], "s", color=track.lines[-1].get_color(), ms=5)
        y_e = _col(run, "y_e", "guidance")
        if y_e is not None:
            cross.plot(_col(run, "time"), y_e, lw=1, label=label)
    plan_view(track)
    track.grid(True, alpha=0.3)
    track.legend(fontsize=8)
    track.set_title("Trajectories (squares: end)")
    cross.axhline(0, color="k", lw=0.5)
    cross.set_xlabel("time [s]")
    cross.set_ylabel("y_e [m]")
    cross.grid(True, alpha=0.3)
    cross.legend(fontsize=8)
    cross.set_title("Cross-track error")
    fig.tight_layout()
    return fig


def _run_label(run, index: int) -> str:
    summary = getattr(run, "summary", {}) or {}
    overrides = summary.get("overrides")
    if overrides:
        return ", ".join(overrides)
    return summary.get("parameter_set") or f"run {index + 1}"


class PlotSpec(NamedTuple):
    """One PNG of write_plots."""
    filename: str
    rows: int
    size: tuple[float, float]   # [inch]
    draw: object                # draw(columns, ax or axes) -> bool


PLOTS = (
    PlotSpec("trajectory.png", 1, (6.5, 6.5), plot_trajectory),
    PlotSpec("errors.png", 2, (8, 5), plot_errors),
    PlotSpec("tracking.png", 4, (8, 9), plot_tracking),
    PlotSpec("sideslip.png", 1, (8, 4), plot_sideslip),
    PlotSpec("control.png", 2, (8, 6), plot_control),
)


def write_plots(columns, folder: Path, limits: dict | None = None) -> list[Path]:
    """Write every plot the columns allow; return the files written. `limits`: the thrust
    limits of plot_control (default: from the run's summary, when `columns` is a Results)."""
    folder = Path(folder)
    if limits is None:
        limits = thrust_limits(getattr(columns, "summary", {}) or {})
    written = []
    t = _col(columns, "time")
    if t is None or len(t) < 2:
        return written
    for spec in PLOTS:
        fig, axes = plt.subplots(spec.rows, 1, figsize=spec.size, sharex=spec.rows > 1,
                                 squeeze=False)
        axes = axes[:, 0]
        target = axes[0] if spec.rows == 1 else axes
        ok = spec.draw(columns, target, thrust_limits=limits) if spec.draw is plot_control \
            else spec.draw(columns, target)
        if ok:
            fig.tight_layout()
            with results.replaced_whole(folder / spec.filename) as partial:
                fig.savefig(partial, dpi=110)
            written.append(folder / spec.filename)
        plt.close(fig)
    return written
