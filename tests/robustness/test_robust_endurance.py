"""Endurance: 10^6 steps through the command line in bounded memory, results streamed to disk.

The system is the faulty test plant alone in its never-failing mode 2 (x = speed t, speed
0.5 m/s), stepped at h = 1 ms for 1000 s. While it runs, the resident set size of the process
(/proc/<pid>/status VmRSS) is sampled every 50 ms together with the simulated time reached in
the results file; the peak over the whole run of the program is its high-water mark VmHWM
(support.robust.finish says why not wait4's ru_maxrss).

What "bounded" means here, and why:
- during the run (from 10 % of the simulated time to the end) the RSS grows by less than
  4 MiB: nothing per step is kept in memory; the rows go to disk;
- over the whole process, the peak stays less than 48 MiB above the RSS at 10 %: after the run
  the summary reads the results back, which costs the 10^6 x 2 float64 values (16 MB) and not
  their text as Python strings (about 250 MB for this file).
"""
import json
import time

import pytest

from support.robust import count_lines, finish, last_time, start

STEPS = 10 ** 6
STEP_S = 1e-3
STOP_S = STEPS * STEP_S          # 1000 s
SPEED_M_S = 0.5                  # the faulty block's default speed (auh_faulty_interface)
RUN_GROWTH_LIMIT_KIB = 4 * 1024
PEAK_ABOVE_RUN_LIMIT_KIB = 48 * 1024


@pytest.mark.endurance
def test_a_million_steps_in_bounded_memory(plant_alone_ssp, tmp_path):
    output = tmp_path / "out"
    args = ["simulate", plant_alone_ssp, "-o", output, "--no-plots", "--set", "plant.mode=2",
            "--stop-time", repr(STOP_S), "--step-size", repr(STEP_S)]
    started = time.monotonic()
    process = start(args, tmp_path, driver=False)
    samples = []  # (simulated time [s], RSS [KiB])

    def sample(rss):
        reached = last_time(output / "results.incomplete.csv")
        if reached is not None:
            samples.append((reached, rss))

    run = finish(process, tmp_path, started, timeout=600, on_poll=sample)
    assert run.returncode == 0, run.text

    results = output / "results.csv"
    assert count_lines(results) == 1 + STEPS + 1  # the header, t = 0 and every step
    last_row = results.read_text()[-200:].splitlines()[-1].split(",")
    assert float(last_row[0]) == STOP_S  # the last step lands on the stop time exactly
    # the plant integrates t by adding h 10^6 times: x = speed t to rounding (about 1e-10)
    assert float(last_row[1]) == pytest.approx(SPEED_M_S * STOP_S, abs=1e-6)
    summary = json.loads((output / "summary.json").read_text())
    assert summary["complete"] is True and summary["samples"] == STEPS + 1

    during = [(t, rss) for t, rss in samples if t >= 0.1 * STOP_S]
    assert len(during) >= 10, samples  # measured at many points of the run
    reference = during[0][1]
    growth = max(rss for _t, rss in during) - reference
    peak_above = run.max_rss_kib - reference
    rate = STEPS / run.seconds
    print(f"endurance: {STEPS} steps in {run.seconds:.1f} s ({rate:.0f} steps/s); RSS at 10 %"
          f" {reference} KiB, growth to the end {growth} KiB over {len(during)} samples, "
          f"peak {run.max_rss_kib} KiB ({peak_above} KiB above)")
    assert growth < RUN_GROWTH_LIMIT_KIB, during
    assert peak_above < PEAK_ABOVE_RUN_LIMIT_KIB, (run.max_rss_kib, reference)
