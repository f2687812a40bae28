"""Regenerate every figure (PNG) under docs/, each by the command that made it.

    python docs/scripts/figures.py                 # all of them (about an hour on two cores)
    python docs/scripts/figures.py --only sweeps   # one group (see --list)
    python docs/scripts/figures.py --list          # each group: its commands and figures

Each group runs its commands into build/figures/<group>/ (the campaigns resume there: a
second call reuses what the first computed) and copies the figures it names into docs/.
The reproduction rewrites docs/reproduction.md's generated blocks and figures itself
(`orchestrator reproduce --document`). tests/docs/test_figures.py checks that every PNG
under docs/ belongs to a group, so that none is left without a way to make it again."""
import argparse
import shlex
import shutil
import subprocess
import sys
from pathlib import Path
from typing import NamedTuple

ROOT = Path(__file__).resolve().parents[2]
OUT = ROOT / "build" / "figures"
ORCHESTRATOR = (sys.executable, "-m", "orchestrator")


class Group(NamedTuple):
    """Commands (run from the checkout's root, `{out}` the group's folder) and the figures
    they make: docs/<target> <- <out>/<made>."""
    name: str
    commands: tuple[tuple[str, ...], ...]
    figures: dict[str, str]


GROUPS = (
    Group("circle", ((*ORCHESTRATOR, "simulate", "ssp/circle.ssp", "-o", "{out}"),),
          {"circle_colos_trajectory.png": "trajectory.png"}),
    Group("sweeps", (
        (*ORCHESTRATOR, "sweep", "ssp/circle.ssp", "-p", "ielos", "--grid",
         "guidance.k_eso=0.1:2:5:log", "--grid", "autopilot.Kp_psi=200:800:4",
         "--stop-time", "100", "-o", "{out}/k_eso-Kp_psi"),
        (*ORCHESTRATOR, "sweep", "ssp/circle.ssp", "-p", "ielos", "--random",
         "vehicle.current_speed=uniform(0,0.2)", "--random",
         "vehicle.current_direction=uniform(0,6.2832)", "--samples", "16", "--seed", "1",
         "--stop-time", "100", "-o", "{out}/current-mc")),
     {"sweep_heatmap_mae_y_e_settled_m.png":
      "k_eso-Kp_psi/sweep_heatmap_mae_y_e_settled_m.png",
      "sweep_histogram.png": "current-mc/sweep_histogram.png"}),
    Group("stability", ((
        *ORCHESTRATOR, "stability", "ssp/circle.ssp", "-p", "ielos", "--set",
        "guidance.path=line(0, 0, 1000, 0)", "--set", "autopilot.heading_bandwidth=1",
        "--stop-time", "60", "--grid", "guidance.k_eso=0.02,0.05,0.1,0.2,0.5,1,2,10",
        "--grid", "autopilot.heading_bandwidth=0.5,0.75,1,1.5,2,3",
        "--mark", "ielos,case1,case2,case3,case4,case5,case6", "--demand-limit",
        "tau_N_demand=2*autopilot.arm_y*autopilot.T_max_h", "--demand-start", "vehicle.y0=1",
        "-o", "{out}"),), {"stability_map.png": "stability.png"}),
    Group("currents", ((sys.executable, "docs/currents/run_study.py", "--out", "{out}"),),
          {"currents_montecarlo.png": ""}),   # the study writes it into docs/ itself
    Group("reproduction", ((*ORCHESTRATOR, "reproduce", "-o", "{out}", "--document",
                            "docs/reproduction.md"),),
          {f"reproduction/fig_{name}.png": "" for name in (
              "cross_track", "sideslip", "stability_map", "torque", "trajectories_overlaid",
              "x_e_convergence")}),   # --document copies them beside the document
)


def figures() -> set[str]:
    """Every figure a group makes, as a path under docs/."""
    return {target for group in GROUPS for target in group.figures}


def shown(command) -> str:
    """A command as one types it: `orchestrator ...`, `python ...`."""
    if tuple(command[:3]) == ORCHESTRATOR:
        return shlex.join(("orchestrator", *command[3:]))
    return shlex.join(("python", *command[1:]))


def run_group(group: Group) -> None:
    out = OUT / group.name
    out.mkdir(parents=True, exist_ok=True)
    for command in group.commands:
        arguments = [part.replace("{out}", str(out)) for part in command]
        print("$", shown(arguments), flush=True)
        subprocess.run(arguments, check=True, cwd=ROOT)
    for target, made in group.figures.items():
        if made:
            shutil.copyfile(out / made, ROOT / "docs" / target)
        print(f"docs/{target}")


def main(argv=None) -> int:
    options = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    options.add_argument("--only", action="append", choices=[g.name for g in GROUPS],
                         help="this group only (repeatable)")
    options.add_argument("--list", action="store_true", help="print the groups and stop")
    args = options.parse_args(argv)
    chosen = [g for g in GROUPS if not args.only or g.name in args.only]
    for group in chosen:
        if args.list:
            print(f"{group.name}: {', '.join(group.figures)}")
            for command in group.commands:
                print("    " + shown(command))
        else:
            run_group(group)
    return 0


if __name__ == "__main__":
    sys.exit(main())
