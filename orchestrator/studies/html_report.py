"""report.html: one run as a self-contained page, for people who would rather look than read.

The page holds everything it shows: the summary (measures, what was run, the command that
runs it again), and interactive charts drawn by plotly.js (the copy the `plotly` package
bundles, inlined): drag a box to zoom, pan from the toolbar, double-click to see the whole
run, hover for the values with their units, click a legend entry to hide or show its line;
the trajectory keeps one metre the same length on both axes. No file or network is needed
to open it (no CDN). Each series is thinned to at most MAX_POINTS samples.
"""
import html
import json
from functools import cache
from pathlib import Path
from typing import NamedTuple

import numpy as np

from ..core.results import find_column
from . import measures

REPORT_NAME = "report.html"
MAX_POINTS = 2000   # samples per series in the page: enough for the eye
COLORS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b")
PATH_COLOR = "#000000"


class Series(NamedTuple):
    """One line of a chart: the variable (found as results.find_column does), how it is
    shown, and a scale from its SI unit (e.g. rad -> deg)."""
    label: str
    variable: str
    component: str
    scale: float = 1.0
    dash: bool = False


class Chart(NamedTuple):
    """A chart over time: its title, the quantity on the y axis and its unit (as shown)."""
    title: str
    quantity: str
    unit: str
    series: tuple[Series, ...]


DEG = float(np.degrees(1.0))   # deg per rad
UNWRAPPED = ("psi", "psi_d")     # headings drawn continuous across +-180 deg
WRAPPED = ("beta", "beta_hat")   # small angles drawn in (-180, 180] deg (COLOS's beta_hat,
                                 # chi_d - psi_d, is given unwrapped: a 2 pi jump on a turn)
TIME_CHARTS = (
    Chart("Path errors", "error", "m", (Series("x_e", "x_e", "guidance"),
                                         Series("y_e", "y_e", "guidance"))),
    Chart("Heading", "heading", "deg", (Series("psi", "psi", "vehicle", DEG),
                                        Series("psi_d", "psi_d", "guidance", DEG, True))),
    Chart("Speed", "speed", "m/s", (Series("U", "U", "vehicle"),
                                    Series("U_d", "U_d", "guidance", dash=True))),
    Chart("Depth (down positive)", "depth", "m", (Series("z", "z", "vehicle"),
                                                  Series("z_d", "z_d", "guidance",
                                                         dash=True))),
    Chart("Yaw rate", "r", "deg/s", (Series("r", "r", "vehicle", DEG),)),
    Chart("Sideslip", "angle", "deg", (Series("beta", "beta", "vehicle", DEG),
                                       Series("beta_hat", "beta_hat", "guidance", DEG, True))),
    Chart("Yaw torque", "tau_N", "N.m", (Series("tau_N", "tau_N", "autopilot"),)),
    Chart("Propeller thrusts", "thrust", "N",
          tuple(Series(f"thrust_{i}", f"thrust_{i}", "autopilot") for i in range(1, 7))),
)


def _rounded(values) -> list[float]:
    """Six significant digits: what the eye can tell apart, a third of the page's size."""
    return [float(f"{v:.6g}") for v in np.asarray(values, dtype=float)]


def time_line(name: str, time, values, unit: str, color: str, dash: bool = False) -> dict:
    """A line over time; hovering shows its value with its unit."""
    return {"type": "scatter", "mode": "lines", "name": name, "x": _rounded(time),
            "y": _rounded(values), "line": {"color": color, "width": 1.5,
                                            "dash": "dash" if dash else "solid"},
            "hovertemplate": f"{html.escape(name)}: %{{y:.5~g}} {unit}<extra></extra>"}


def plan_line(name: str, east, north, time, color: str, dash: bool = False) -> dict:
    """A line in the horizontal plane (east on x, north on y); hovering shows where and when."""
    return {"type": "scatter", "mode": "lines", "name": name, "x": _rounded(east),
            "y": _rounded(north), "customdata": _rounded(time),
            "line": {"color": color, "width": 1.5, "dash": "dash" if dash else "solid"},
            "hovertemplate": f"{html.escape(name)}<br>east %{{x:.3f}} m, north %{{y:.3f}} m"
                             "<br>t = %{customdata:.2f} s<extra></extra>"}


def time_chart(chart_id: str, title: str, quantity: str, unit: str, lines: list) -> dict:
    """A chart over time: the lines share the hover label of the time under the cursor."""
    layout = {"height": 340, "margin": {"l": 70, "r": 20, "t": 20, "b": 50},
              "hovermode": "x unified", "showlegend": True,
              "legend": {"orientation": "h", "y": -0.22},
              "xaxis": {"title": {"text": "time [s]"},
                        "unifiedhovertitle": {"text": "t = %{x:.2f} s"}},
              "yaxis": {"title": {"text": f"{quantity} [{unit}]"}}}
    return {"id": chart_id, "title": title, "data": lines, "layout": layout}


def plan_chart(title: str, lines: list) -> dict:
    """The trajectory seen from above, one metre the same length on both axes."""
    layout = {"height": 520, "margin": {"l": 70, "r": 20, "t": 20, "b": 50},
              "hovermode": "closest", "showlegend": True,
              "legend": {"orientation": "h", "y": -0.14},
              "xaxis": {"title": {"text": "y (east) [m]"}},
              "yaxis": {"title": {"text": "x (north) [m]"}, "scaleanchor": "x",
                        "scaleratio": 1}}
    return {"id": "trajectory", "title": title, "data": lines, "layout": layout}


def chart_data(columns) -> list[dict]:
    """The charts the columns allow, as plotly.js figures (id, title, data, layout)."""
    t = columns.get("time")
    if t is None or len(t) < 2:
        return []
    stride = measures.stride_for_points(columns, MAX_POINTS)
    charts = []
    track = _trajectory(columns, stride)
    if track is not None:
        charts.append(track)
    for index, chart in enumerate(TIME_CHARTS):
        lines = []
        for series in chart.series:
            values = _values(columns, series, stride)
            if values is not None and (np.any(values) or series.variable in ("y_e", "z")):
                lines.append(time_line(series.label, t[::stride], values, chart.unit,
                                       COLORS[len(lines) % len(COLORS)], series.dash))
        if lines:
            charts.append(time_chart(f"chart{index}", chart.title, chart.quantity,
                                     chart.unit, lines))
    return charts


def _values(columns, series: Series, stride: int):
    name = find_column(columns, series.variable, (series.component,))
    if name is None:
        return None
    values = columns[name][::stride]   # in its SI unit
    if series.variable in UNWRAPPED:
        values = np.unwrap(values)
    elif series.variable in WRAPPED:
        values = np.angle(np.exp(1j * values))
    return values * series.scale


def _trajectory(columns, stride: int) -> dict | None:
    x = find_column(columns, "x", ("vehicle",))
    y = find_column(columns, "y", ("vehicle",))
    if x is None or y is None:
        return None
    time = columns["time"][::stride]
    lines = []
    xp, yp = find_column(columns, "x_p", ("guidance",)), find_column(columns, "y_p",
                                                                      ("guidance",))
    if xp is not None and yp is not None:
        lines.append(plan_line("path", columns[yp][::stride], columns[xp][::stride], time,
                               PATH_COLOR, dash=True))
    lines.append(plan_line("vehicle", columns[y][::stride], columns[x][::stride], time,
                           COLORS[0]))
    return plan_chart("Trajectory (NED seen from above)", lines)


def _summary_rows(summary: dict) -> str:
    keys = ("ssp", "parameter_set", "algorithm", "start_time_s", "stop_time_s", "step_size_s",
            "overrides", "output_interval_s", "output_variables", "complete", "error",
            "mae_x_e_m", "mae_y_e_m", "mae_x_e_settled_m", "mae_y_e_settled_m",
            "max_abs_y_e_settled_m", "mean_abs_tau_N_Nm", "simulated_time_s", "wall_time_s",
            "archive_sha256", "versions")
    rows = [f"<tr><th>{html.escape(key)}</th><td>{html.escape(_text(summary[key]))}</td></tr>"
            for key in keys if key in summary]
    return "\n".join(rows)


def _text(value) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    return value if isinstance(value, str) else json.dumps(value)


PAGE = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{title}</title>
<style>
body {{ font-family: sans-serif; margin: 1.5em auto; max-width: 900px; color: #222; }}
table {{ border-collapse: collapse; font-size: 0.85em; }}
th, td {{ text-align: left; padding: 2px 8px; border-bottom: 1px solid #ddd;
          vertical-align: top; word-break: break-all; }}
code {{ word-break: break-all; }}
</style>
<script>{plotly}</script>
</head><body>
<h1>{title}</h1>
{intro}
<table>
{summary}
</table>
<p>Charts: drag a box to zoom, pan with the toolbar's cross, double-click to see the whole
run; hover for the values; click a legend entry to hide or show its line.</p>
{figures}
<script>
const CHARTS = {charts};
const CONFIG = {{responsive: true, displaylogo: false,
                modeBarButtonsToRemove: ["select2d", "lasso2d"]}};
window.chartsDrawn = Promise.all(CHARTS.map(
  chart => Plotly.newPlot(chart.id, chart.data, chart.layout, CONFIG)));
</script>
</body></html>
"""


@cache
def plotly_script() -> str:
    """plotly.js as the `plotly` package bundles it (read once)."""
    from plotly.offline import get_plotlyjs
    return get_plotlyjs()


def page(title: str, intro: str, table_rows: str, charts: list[dict]) -> str:
    """A self-contained page: a title, an introduction (HTML), a table (HTML rows) and the
    charts (plotly.js figures, as chart_data makes them)."""
    figures = "\n".join(f'<h2>{html.escape(c["title"])}</h2>\n<div class="figure" '
                        f'id="{c["id"]}"></div>' for c in charts)
    return PAGE.format(title=html.escape(title), intro=intro, summary=table_rows,
                       figures=figures, plotly=plotly_script(),
                       charts=json.dumps(charts, separators=(",", ":")).replace("</", "<\\/"))


def render(columns, summary: dict) -> str:
    """The page of one run (columns: component.variable -> arrays; summary: summary.json)."""
    status = "complete" if summary.get("complete") else "INCOMPLETE"
    title = f"Run {status}: {summary.get('ssp', '')} " \
            f"[{summary.get('parameter_set') or 'default set'}]"
    command = summary.get("command", "")
    return page(title, f"<p>Run again with: <code>{html.escape(command)}</code></p>"
                if command else "", _summary_rows(summary),
                chart_data(columns))


COMPARED = (("y_e", "Cross-track error", "y_e", "m"), ("x_e", "Along-track error", "x_e", "m"),
            ("tau_N", "Yaw torque", "tau_N", "N.m"))


def comparison_charts(series: dict) -> list[dict]:
    """Charts of a comparison: law -> its downsampled series (compare.SERIES keys)."""
    drawn = {law: s for law, s in series.items() if s.get("time")}
    colors = {law: COLORS[index % len(COLORS)] for index, law in enumerate(drawn)}
    charts = []
    track = [plan_line(law.upper(), s["y"], s["x"], s["time"], colors[law])
             for law, s in drawn.items() if "x" in s and "y" in s]
    first = next(iter(drawn.values()), {})
    if "x_p" in first and "y_p" in first:
        track.insert(0, plan_line("path", first["y_p"], first["x_p"], first["time"],
                                  PATH_COLOR, dash=True))
    if track:
        charts.append(plan_chart("Trajectories (NED seen from above)", track))
    for key, title, quantity, unit in COMPARED:
        lines = [time_line(law.upper(), s["time"], s[key], unit, colors[law])
                 for law, s in drawn.items() if key in s]
        if lines:
            charts.append(time_chart(f"compare_{key}", title, quantity, unit, lines))
    return charts


def render_comparison(header: list[str], rows: list[list[str]], series: dict,
                      title: str) -> str:
    """The page of a comparison: its table (header, rows) and the laws' charts."""
    cells = ["<tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in header) + "</tr>"]
    cells += ["<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in row) + "</tr>"
              for row in rows]
    return page(title, "", "\n".join(cells), comparison_charts(series))


def write_page(folder: Path, name: str, text: str) -> Path:
    """Write a page into `folder`, whole or not at all; an OutputError if it cannot be
    written."""
    from ..core.results import write_text_whole
    return write_text_whole(Path(folder) / name, text)


def write_run_report(outcome) -> Path:
    """report.html beside a run's results.csv (outcome: a core.results.Results)."""
    return write_page(outcome.folder, REPORT_NAME, render(outcome.columns, outcome.summary))
