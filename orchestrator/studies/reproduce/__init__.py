"""`orchestrator reproduce`: the paper's six simulation cases and its pool scenario, as a report.

One command runs every simulation the report needs (in parallel worker processes), evaluates the
issue's criteria from the numbers, and writes into the output folder:

- `report.md`: the tables (ours beside the paper's, and their ratio), the figures, the criteria
  met and not met, every claim of the paper with our evidence, and the studies beyond the paper;
- `report.json`: every number the report shows (tests and CI check the criteria from it);
- `fig_*.png`: trajectories against the circle (one per case, and all six overlaid on the
  paper's axes beside the near-ideal heading), y_e of all cases, beta_hat against the true beta
  and tau_N for cases 3 to 6, the x_e MAE against the step, the stability map, the pool
  scenario, the bandwidth sweep, the currents.

Every MAE is over the samples on the uniform time grid of the run (paper eq. 33): mean |x_e| and
mean |y_e| over the whole run, as `orchestrator simulate` computes them (studies.measures).

The parts: `paper` (the published tables and the scenarios' constants), `plan` (which runs the
report needs), `running` (the runs in worker processes) and `metrics` (each run's measures),
`analysis` (the steady LOS offset and the linearised loop, `loop_matrix`, which explains the
limit cycle of ELOS and IELOS), `boundary` (the stability boundary in k and the growing mode at
the paper's k through the FMUs, `studies.stability`, against the linearisation; the analytic
stability map), `criteria` (the criteria, the first ones with their replacement, the paper's
claims), `report` (report.json's numbers, the x_e convergence in h), `figures`, `markdown`
(report.md and the blocks of docs/reproduction.md), `document` (`--document`: those blocks
rewritten in place) and `command` (the command line). docs/reproduction.md tells the findings.
"""
from .analysis import (alos_adaptation_time_s, dominant_mode, fmu_parameter_defaults,
                       los_steady_offset, loop_matrix, plant_parameters, pool_stability,
                       sampling_offset_m, stability_analysis, steady_turn_sideslip)
from .command import reproduce
from .criteria import evaluate_criteria, evaluate_new_criteria, paper_claims, relative_error
from .figures import write_figures
from .markdown import markdown
from .metrics import LAST_WINDOW_S, along_track_balance, run_metrics
from .paper import (ALOS_GAIN_CIRCLE, CASE_KAPPA, CASE_LAW, CASES, CIRCLE_DELTA_M,
                    CIRCLE_DURATION_S, CIRCLE_RADIUS_M, CIRCLE_SPEED_M_S, GUIDANCE_DT_INTERNAL_S,
                    ILOS_SIGMA_M_S, PAPER_MAE, PAPER_POOL_MAE, POOL_ALOS_GAIN, POOL_DELTA_M,
                    POOL_ESO_GAIN, POOL_SPEED_M_S)
from .plan import ARCHIVE_NAMES, RunSpec, archives, circle_step_size, plan, unique_runs
from .report import build_report
from .running import execute, run_all
from ..measures import max_rate_deg_s
