"""`orchestrator reproduce`: the run of the whole report, and its command line."""
import json
import time as clock
from pathlib import Path

from ... import api
from ..guidance_laws import law_codes
from ..workers import check_worker_count
from .figures import write_figures
from .markdown import markdown
from .plan import ARCHIVES, GUIDANCE_FMU, circle_step_size, plan, unique_runs
from .report import build_report, finite_or_none, json_default
from .running import run_all


def reproduce(output_dir, *, quick=False, workers=2, log=print) -> dict:
    """Run the plan, write report.md, report.json and the figures into output_dir; return the
    report dictionary."""
    check_worker_count(workers)
    started = clock.monotonic()
    folder = Path(output_dir)
    folder.mkdir(parents=True, exist_ok=True)
    for archive in ARCHIVES.values():
        api.ensure_built(archive, log=log)
    step = circle_step_size()
    items = plan(quick, step, law_codes(GUIDANCE_FMU))
    specs = unique_runs(items)
    log(f"reproduce ({'quick' if quick else 'full'}): {len(specs)} simulations on {workers} "
        "worker processes")
    outcomes = run_all(specs, workers, log=log)
    report = build_report(items, outcomes, quick=quick, step=step,
                          wall_time_s=clock.monotonic() - started, workers=workers)
    figures = write_figures(items, outcomes, report, folder)
    report["figures"] = figures
    report["wall_time_s"] = clock.monotonic() - started
    (folder / "report.json").write_text(
        json.dumps(finite_or_none(report), indent=1, default=json_default) + "\n")
    (folder / "report.md").write_text(markdown(report, figures))
    return report


def cmd_reproduce(args) -> int:
    report = reproduce(args.output, quick=args.quick, workers=args.workers, log=args.log)
    met = sum(c["met"] for c in report["criteria"])
    print(f"report: {Path(args.output) / 'report.md'} ({report['wall_time_s']:.0f} s)")
    print(f"criteria met: {met} of {len(report['criteria'])}")
    for criterion in report["criteria"]:
        print(f"  [{'x' if criterion['met'] else ' '}] {criterion['criterion']}: "
              f"{criterion['value']}")
    return 0


def add_parser(subparsers) -> None:
    """Register `orchestrator reproduce` on the CLI's subparsers."""
    p = subparsers.add_parser("reproduce", help="run the paper's six cases and pool scenario "
                              "and write a report (Markdown, PNG figures, JSON)")
    p.add_argument("-o", "--output", default="results/reproduction",
                   help="output folder (default: results/reproduction)")
    p.add_argument("--quick", action="store_true", help="the CI version: the six cases and "
                   "their step halving in full, fewer sweep points, currents and pool starts")
    p.add_argument("--workers", type=int, default=2, help="parallel worker processes (default 2)")
    p.set_defaults(func=cmd_reproduce)
