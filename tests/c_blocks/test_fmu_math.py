"""fmus/c_common/fmu_math.c: fmu_hypot is sqrt(x^2 + y^2) correctly rounded (against the
exact root computed with 60-digit decimals, an independent truth), hence equal to CPython's
math.hypot, which the Python models use."""
import ctypes
import math
import random
import shutil
import subprocess
from decimal import Decimal, getcontext
from pathlib import Path

import pytest

from orchestrator.builder import cbuild

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def fmu_hypot(tmp_path_factory):
    if shutil.which(cbuild.COMPILER) is None:
        pytest.skip(f"{cbuild.COMPILER} is not installed")
    library = tmp_path_factory.mktemp("fmu_math") / "fmu_math.so"
    flags = [f for f in cbuild.COMPILE_FLAGS if f != "-fvisibility=hidden"]
    subprocess.run([cbuild.COMPILER, *flags, "-o", str(library),
                    str(ROOT / "fmus" / "c_common" / "fmu_math.c"), "-lm"], check=True)
    function = ctypes.CDLL(str(library)).fmu_hypot
    function.restype = ctypes.c_double
    function.argtypes = [ctypes.c_double, ctypes.c_double]
    return function


def correctly_rounded_hypot(x, y):
    getcontext().prec = 60  # exact squares need 34 digits; the root is then rounded once
    return float((Decimal(x) ** 2 + Decimal(y) ** 2).sqrt())


def test_random_pairs_are_correctly_rounded_like_python(fmu_hypot):
    generator = random.Random(17)
    for k in range(20000):
        x = generator.uniform(-1.0, 1.0) * 10.0 ** generator.uniform(-30, 30)
        y = x * generator.uniform(0.5, 2.0) if k % 2 else \
            generator.uniform(-1.0, 1.0) * 10.0 ** generator.uniform(-30, 30)
        result = fmu_hypot(x, y)
        assert result == correctly_rounded_hypot(x, y), (x, y)
        assert result == math.hypot(x, y), (x, y)


@pytest.mark.parametrize("x, y", [
    (0.0, 0.0), (-0.0, 0.0), (3.0, 4.0), (-5.0, 12.0), (1.0, 1e-20), (1e308, 1e308),
    (1e-310, 3e-310), (0.5, 0.5), (2.0 ** 500, 2.0 ** -500), (math.inf, math.nan),
    (math.nan, -math.inf), (math.nan, 1.0), (-math.inf, 2.0)])
def test_edges_as_python(fmu_hypot, x, y):
    expected = math.hypot(x, y)
    result = fmu_hypot(x, y)
    assert result == expected or (math.isnan(result) and math.isnan(expected))
