"""`orchestrator crosscheck` writes guidance.fmu in the FMI cross-check layout, and fmpy's
cross-check validation of that folder finds no problem."""
import math
import subprocess
import sys

import numpy as np
from fmpy.cross_check.validate_vendor_repo import read_csv, validate_test_fmu
from fmpy.util import read_ref_opt_file


def test_crosscheck_folder_validates(built, tmp_path):
    run = subprocess.run([sys.executable, "-m", "orchestrator", "crosscheck", "-o",
                          str(tmp_path)], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    folder = tmp_path / "fmus" / "2.0" / "cs" / "linux64" / "auh-cosim" / "0.1.0" / "guidance"
    for name in ("guidance.fmu", "guidance_in.csv", "guidance_ref.csv", "guidance_ref.opt",
                 "ReadMe.md"):
        assert (folder / name).is_file(), name
    assert validate_test_fmu(str(folder)) == []
    options = read_ref_opt_file(str(folder / "guidance_ref.opt"))
    reference = read_csv(str(folder / "guidance_ref.csv"))
    inputs = read_csv(str(folder / "guidance_in.csv"))
    assert reference["time"][-1] == options["StopTime"] and len(reference) == len(inputs)
    # independent truth at t = 0: the path point is (10, 0) on the R = 10 m circle, alpha =
    # pi/2, and every law starts from psi_d = alpha + atan(-y_e / Delta) (Delta the FMU's
    # default, the recommended 5 m: the cross-check runs the FMU at its defaults)
    import auh_guidance_model as guidance
    lookahead = guidance.DEFAULT_PARAMETERS["Delta"]
    x0, y0 = inputs["x"][0], inputs["y"][0]
    y_e = -math.sin(math.pi / 2) * (x0 - 10.0) + math.cos(math.pi / 2) * y0
    assert abs(reference["y_e"][0] - y_e) < 1e-12
    assert abs(reference["psi_d"][0] - (math.pi / 2 + math.atan(-y_e / lookahead))) < 1e-12
    assert np.ptp(reference["w_path"]) > 0.5
