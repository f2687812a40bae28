"""Benchmark: how fast the circle system runs, and what the FMI layer costs.

    python tests/benchmarks/bench_circle.py [--stop-time 30]

Prints the wall time of the same system (vehicle, guidance, autopilot; case 6; h = 0.01 s)
run six ways, and each as a ratio to the first, measured in this same run:
  1. the three plain-Python models stepped directly, Gauss-Seidel, no FMI (the baseline: the
     cost of the physics and the guidance themselves);
  2. the orchestrator, Gauss-Seidel (fmpy FMU2Slave, batched get/set);
  3. the orchestrator, Jacobi;
  4. the orchestrator, Gauss-Seidel, the vehicle in a child process (--isolate vehicle);
  5. the orchestrator, Gauss-Seidel, every FMU in a child process (--isolate all): what crash
     protection costs, one pipe round trip per component and step (core/isolation.py);
  6. libcosim (libcosimpy) on the same archive, in a subprocess (its start-up included);
then the orchestrator (Gauss-Seidel) on the circle with native C blocks: circle_c (C plant),
circle_native (C guidance and C plant), circle_fmi3 (their FMI 3.0 builds), and the ratio of
the pythonfmu circle to circle_native.
Not a test: figures depend on the machine.
"""
import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
for block in ("guidance", "vehicle", "autopilot"):
    sys.path.insert(0, str(ROOT / "fmus" / block))

import auh_autopilot_model  # noqa: E402
import auh_guidance_model  # noqa: E402
import auh_vehicle_model  # noqa: E402

from orchestrator import api  # noqa: E402


def plain_models(stop_time: float, h: float) -> float:
    vehicle = auh_vehicle_model.VehicleModel({"u0": 0.5})
    guidance = auh_guidance_model.GuidanceModel({})
    autopilot = auh_autopilot_model.AutopilotModel({})
    vehicle.start({"tau_X": 0.0, "tau_Z": 0.0, "tau_N": 0.0})
    v = vehicle.outputs
    guidance.start({k: v[k] for k in ("x", "y", "psi", "u", "v")})
    g = guidance.outputs
    inputs_a = lambda: {"psi_d": g["psi_d"], "U_d": g["U_d"], "z_d": g["z_d"],  # noqa: E731
                        "psi": v["psi"], "r": v["r"], "u": v["u"], "z": v["z"],
                        "w": v["w"], "r_d": 0.0}
    autopilot.start(inputs_a())
    a = autopilot.outputs
    started = time.perf_counter()
    for _ in range(round(stop_time / h)):
        vehicle.step({"tau_X": a["tau_X"], "tau_Z": a["tau_Z"], "tau_N": a["tau_N"]}, h)
        guidance.step({k: v[k] for k in ("x", "y", "psi", "u", "v")}, h)
        autopilot.step(inputs_a(), h)
    return time.perf_counter() - started


def orchestrator_run(archive: Path, stop_time: float, algorithm: str,
                     isolate="auto") -> float:
    with tempfile.TemporaryDirectory() as out:
        started = time.perf_counter()
        api.simulate(archive, stop_time=stop_time, algorithm=algorithm, output_dir=out,
                     make_plots=False, log=lambda _m: None, isolate=isolate)
        return time.perf_counter() - started


def libcosim_run(archive: Path, stop_time: float) -> float:
    script = ROOT / "tests" / "orchestrator" / "libcosim_run.py"
    started = time.perf_counter()
    subprocess.run([sys.executable, str(script), str(archive), str(stop_time), "0.01",
                    "vehicle.x"], check=True, capture_output=True)
    return time.perf_counter() - started


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stop-time", type=float, default=30.0)
    args = parser.parse_args()
    archive = api.ensure_built(ROOT / "ssp" / "circle.ssp", log=lambda _m: None)
    rows = [("plain-Python models, no FMI (baseline)", plain_models(args.stop_time, 0.01)),
            ("orchestrator, Gauss-Seidel", orchestrator_run(archive, args.stop_time,
                                                             "gauss-seidel")),
            ("orchestrator, Jacobi", orchestrator_run(archive, args.stop_time, "jacobi")),
            ("orchestrator, G-S, vehicle isolated", orchestrator_run(
                archive, args.stop_time, "gauss-seidel", ["vehicle"])),
            ("orchestrator, G-S, every FMU isolated", orchestrator_run(
                archive, args.stop_time, "gauss-seidel", "all"))]
    try:
        rows.append(("libcosim (subprocess, start-up included)",
                     libcosim_run(archive, args.stop_time)))
    except (subprocess.CalledProcessError, FileNotFoundError) as error:
        print(f"libcosim not run: {error}")
    for name, label in (("circle_c", "orchestrator, circle_c (C plant)"),
                        ("circle_native", "orchestrator, circle_native (C guidance + plant)"),
                        ("circle_fmi3", "orchestrator, circle_fmi3 (their FMI 3.0 builds)")):
        native = api.ensure_built(ROOT / "ssp" / f"{name}.ssp", log=lambda _m: None)
        rows.append((label, orchestrator_run(native, args.stop_time, "gauss-seidel")))
    base = rows[0][1]
    steps = round(args.stop_time / 0.01)
    print(f"circle system, {args.stop_time:g} s simulated, {steps} steps of 0.01 s")
    print(f"{'':48} {'wall [s]':>9} {'us/step':>9} {'x baseline':>11}")
    for label, seconds in rows:
        print(f"{label:48} {seconds:9.3f} {1e6 * seconds / steps:9.1f} {seconds / base:11.2f}")
    timings = dict(rows)
    print(f"pythonfmu circle / circle_native: "
          f"{timings['orchestrator, Gauss-Seidel'] / timings[rows[-2][0]]:.2f}")


if __name__ == "__main__":
    main()
