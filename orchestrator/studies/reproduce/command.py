"""`orchestrator reproduce`: the run of the whole report (its command line is in cli.py)."""
import json
import time as clock
from pathlib import Path

from ...builder.project import Project
from ..guidance_laws import law_codes
from ..run import ensure_built
from ...core import campaign
from .figures import write_figures
from .markdown import markdown
from .plan import GUIDANCE_FMU, archives, circle_step_size, plan, unique_runs
from .report import build_report, finite_or_none, json_default
from .running import run_all


def reproduce(output_dir, *, quick=False, workers=2, log=print, project=None,
              scheduler=None) -> dict:
    """Run the plan on the archives of `project` (default: the one the current folder is in),
    on `workers` local processes or `scheduler`'s Dask cluster; write report.md, report.json
    and the figures into output_dir (the finished runs in its .campaign/, so that a report
    interrupted is resumed); return the report."""
    cluster = campaign.Cluster(workers, scheduler)
    cluster.check()
    project = Project.around() if project is None else project
    started = clock.monotonic()
    folder = Path(output_dir)
    folder.mkdir(parents=True, exist_ok=True)
    paths = archives(project)
    for archive in paths.values():
        ensure_built(archive, project, log=log)
    step = circle_step_size(paths["circle"])
    items = plan(quick, step, law_codes(project.build_dir / GUIDANCE_FMU))
    specs = unique_runs(items)
    log(f"reproduce ({'quick' if quick else 'full'}): {len(specs)} simulations on "
        f"{scheduler or f'{workers} local worker processes'}")
    outcomes = run_all(specs, cluster, paths, log=log,
                       store=campaign.Store(folder / campaign.STORE_FOLDER))
    report = build_report(items, outcomes, quick=quick, step=step,
                          wall_time_s=clock.monotonic() - started, workers=workers,
                          build_dir=project.build_dir, pool=paths["pool"])
    figures = write_figures(items, outcomes, report, folder)
    report["figures"] = figures
    report["wall_time_s"] = clock.monotonic() - started
    (folder / "report.json").write_text(
        json.dumps(finite_or_none(report), indent=1, default=json_default) + "\n")
    (folder / "report.md").write_text(markdown(report, figures))
    return report
