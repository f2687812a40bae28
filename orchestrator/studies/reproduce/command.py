"""`orchestrator reproduce`: the run of the whole report (its command line is in cli.py)."""
import json
import time as clock
from pathlib import Path

from ...builder.project import Project
from ..guidance_laws import law_codes
from ..run import ensure_built
from ...core import campaign, results
from .analysis import plant_parameters
from .boundary import analytic_map, boundary_study
from .document import update_document
from .figures import write_figures
from .markdown import markdown
from .plan import (CASE_GUIDANCE, GUIDANCE_FMU, archives, circle_step_size, plan,
                   unique_runs)

STABILITY_MAP_FIGURE = "fig_stability_map.png"
from .report import build_report, finite_or_none, json_default
from .running import run_all


def _stability_map(report: dict, plant: dict, folder: Path) -> str:
    """The analytic stability map (k against heading bandwidth) with the paper's ESO cases."""
    from ..stability_figure import write_map   # matplotlib only when plotting
    cases = {f"case {c}": CASE_GUIDANCE[c][1] for c in (3, 4, 5, 6)}
    report["stability_map"] = analytic_map(plant, cases)
    return write_map(report["stability_map"], folder, STABILITY_MAP_FIGURE, dpi=80)


def reproduce(output_dir, *, quick=False, workers=2, log=print, project=None,
              scheduler=None, document=None) -> dict:
    """Run the plan on the archives of `project` (default: the one the current folder is in),
    on `workers` local processes or `scheduler`'s Dask cluster; write report.md, report.json
    and the figures into output_dir (the finished runs in its .campaign/, so that a report
    interrupted is resumed); with `document`, rewrite that Markdown file's generated blocks
    (document.py); return the report."""
    cluster = campaign.Cluster(workers, scheduler)
    cluster.check()
    project = Project.around() if project is None else project
    started = clock.monotonic()
    folder = results.make_output_folder(output_dir)
    with campaign.campaign_folder(folder):
        return _reproduce_in(folder, project, quick, cluster, log, document, started)


def _reproduce_in(folder: Path, project, quick: bool, cluster: campaign.Cluster, log,
                  document, started: float) -> dict:
    """reproduce in its locked output folder (see reproduce)."""
    workers, scheduler = cluster.workers, cluster.scheduler
    paths = archives(project)
    for archive in paths.values():
        ensure_built(archive, project, log=log)
    step = circle_step_size(paths["circle"])
    items = plan(quick, step, law_codes(project.build_dir / GUIDANCE_FMU))
    specs = unique_runs(items)
    log(f"reproduce ({'quick' if quick else 'full'}): {len(specs)} simulations on "
        f"{scheduler or f'{workers} local worker processes'}")
    runs = run_all(specs, cluster, paths, log=log,
                   store=campaign.Store.of_campaign(folder))
    outcomes = runs.outcomes
    plant = plant_parameters(project.build_dir)
    boundary = boundary_study(paths["circle"], plant, folder, workers=workers,
                              scheduler=scheduler, log=log)
    report = build_report(items, outcomes, quick=quick, step=step,
                          wall_time_s=clock.monotonic() - started, workers=workers,
                          build_dir=project.build_dir, pool=paths["pool"], boundary=boundary)
    figures = write_figures(items, outcomes, report, folder)
    figures.append(_stability_map(report, plant, folder))
    report["figures"] = figures
    report["wall_time_s"] = clock.monotonic() - started
    report["resumed_runs"] = runs.resumed
    results.write_text_whole(folder / "report.json", json.dumps(
        finite_or_none(report), indent=1, default=json_default) + "\n")
    results.write_text_whole(folder / "report.md", markdown(report, figures))
    if document is not None:
        copied = update_document(document, report, folder)
        log(f"updated {document} ({len(copied)} figures copied beside it)")
    return report
