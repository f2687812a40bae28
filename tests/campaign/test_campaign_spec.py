"""core/campaign_spec.py: grids, ranges and random draws, as properties over many inputs."""
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from orchestrator.core import campaign_spec as spec
from orchestrator.core.errors import ParameterError

finite = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False, allow_infinity=False)
positive = st.floats(min_value=1e-6, max_value=1e6, allow_nan=False, allow_infinity=False)
counts = st.integers(min_value=2, max_value=200)


def distinct_range_or_refused(text: str, expected: list[float]) -> list[float] | None:
    """The values of the range `text`; None when it is refused because two of them are the
    same float (equal ends, or ends too close for `count` values), which `expected`, the
    range computed directly, must then show."""
    try:
        return [float(v) for v in spec.parse_grid(text).values]
    except ParameterError as error:
        assert "given twice" in str(error)
        assert len(set(expected)) < len(expected)
        return None


@given(finite, finite, counts)
def test_a_linear_range_has_n_evenly_spaced_values_with_exact_ends(low, high, count):
    values = distinct_range_or_refused(f"a.b={low!r}:{high!r}:{count}",
                                       spec.linear_range(low, high, count))
    if values is None:
        return
    assert len(values) == count and values[0] == low and values[-1] == high
    step = (high - low) / (count - 1)
    for i, value in enumerate(values):
        assert value == pytest.approx(low + i * step, rel=1e-12, abs=1e-9 * max(1, abs(high),
                                                                              abs(low)))
    assert values == sorted(values) or values == sorted(values, reverse=True)


@given(positive, positive, counts)
def test_a_log_range_has_a_constant_ratio_and_exact_ends(low, high, count):
    values = distinct_range_or_refused(f"a.b={low!r}:{high!r}:{count}:log",
                                       spec.log_range(low, high, count))
    if values is None:
        return
    assert len(values) == count and values[0] == low and values[-1] == high
    ratio = (high / low) ** (1.0 / (count - 1))
    for previous, value in zip(values, values[1:]):
        assert value / previous == pytest.approx(ratio, rel=1e-9)


def as_value(text: str):
    """What a grid value is: its number if it reads as one (`3` and `3.0` are one value),
    else its text."""
    try:
        return float(text)
    except ValueError:
        return text


@given(st.lists(st.text(alphabet="abcxyz0123456789.-", min_size=1, max_size=8).filter(
    lambda t: ":" not in t), min_size=1, max_size=6, unique_by=as_value))
def test_a_value_list_comes_back_as_given(texts):
    assert spec.parse_grid("c.v=" + ",".join(texts)).values == tuple(texts)


@given(st.lists(st.text(alphabet="abcxyz0123456789.-", min_size=1, max_size=8).filter(
    lambda t: ":" not in t), min_size=2, max_size=6))
def test_a_value_list_with_one_value_twice_is_refused(texts):
    if len({as_value(text) for text in texts}) == len(texts):
        texts = [*texts, texts[0] + ".0" if isinstance(as_value(texts[0]), float) and
                 "." not in texts[0] and "e" not in texts[0].lower() else texts[0]]
    with pytest.raises(ParameterError, match="given twice"):
        spec.parse_grid("c.v=" + ",".join(texts))


@given(st.text(max_size=40))
@settings(max_examples=300)
def test_any_text_is_a_grid_or_a_parameter_error(text):
    """Whatever is typed, the parser gives a well-formed axis or distribution, or refuses it
    naming its option and the text: never another exception, never a half-read spec."""
    for parse, option in ((spec.parse_grid, "--grid"), (spec.parse_random, "--random")):
        try:
            parsed = parse("c.v=" + text)
        except ParameterError as error:
            assert error.element == option and error.value == "c.v=" + text
            continue
        assert parsed.name == "c.v"
        if option == "--grid":
            assert parsed.values and all(v and v == v.strip() for v in parsed.values)
            assert len(set(parsed.values)) == len(parsed.values)
        else:
            assert parsed.kind in ("uniform", "normal")
            assert math.isfinite(parsed.first) and math.isfinite(parsed.second)


@pytest.mark.parametrize("option, text, fragment", [
    ("grid", "c.v=", "empty grid value"),
    ("grid", "c.v=1,,2", "empty grid value"),
    ("grid", "c.v=1,1", "given twice"),
    ("grid", "c.v=0:1", "a:b:n or a:b:n:log"),
    ("grid", "c.v=0:1:x", "a:b:n or a:b:n:log"),
    ("grid", "c.v=0:1:0", "count of a range"),
    ("grid", "c.v=0:1:5:log", "log range needs ends > 0"),
    ("grid", "cv=1,2", "COMPONENT.VARIABLE"),
    ("grid", "c.v", "no '='"),
    ("random", "c.v=uniform(2,1)", "a < b"),
    ("random", "c.v=normal(0,0)", "sigma > 0"),
    ("random", "c.v=gauss(0,1)", "uniform(a,b) or normal(mu,sigma)"),
    ("random", "c.v=uniform(0,1", "uniform(a,b) or normal(mu,sigma)"),
])
def test_a_malformed_spec_names_the_option_and_the_text(option, text, fragment):
    parse = spec.parse_grid if option == "grid" else spec.parse_random
    with pytest.raises(ParameterError) as error:
        parse(text)
    assert f"--{option}" in str(error.value) and fragment in str(error.value)
    assert repr(text) in str(error.value)


@given(st.integers(0, 2 ** 32 - 1), st.integers(1, 50))
@settings(deadline=None)   # the first call imports numpy
def test_the_same_seed_gives_the_same_draws_and_uniform_stays_inside(seed, samples):
    randoms = ["c.u=uniform(-1,3)", "c.n=normal(5,0.5)"]
    first = spec.points([], randoms, samples, seed)
    assert first == spec.points([], randoms, samples, seed) and len(first) == samples
    assert all(-1 <= float(point["c.u"]) < 3 for point in first)


def test_the_draws_have_the_distributions_moments():
    """Against the analytic moments: uniform(a,b) has mean (a+b)/2 and variance (b-a)^2/12,
    normal(mu,sigma) mean mu and variance sigma^2; with n = 20000 draws the sample mean is
    within 5 standard errors (sigma/sqrt(n)) of the truth."""
    n = 20000
    draws = spec.draws([spec.parse_random("c.u=uniform(2,6)"),
                        spec.parse_random("c.n=normal(-1,0.3)")], n, seed=7)
    u = [d["c.u"] for d in draws]
    g = [d["c.n"] for d in draws]
    for values, mean, std in ((u, 4.0, 4 / math.sqrt(12)), (g, -1.0, 0.3)):
        sample_mean = sum(values) / n
        sample_std = math.sqrt(sum((v - sample_mean) ** 2 for v in values) / (n - 1))
        assert abs(sample_mean - mean) < 5 * std / math.sqrt(n)
        assert sample_std == pytest.approx(std, rel=0.03)


@given(st.lists(st.integers(1, 4), min_size=0, max_size=3), st.integers(1, 4))
@settings(deadline=None)
def test_grids_and_draws_make_their_product_with_common_draws(sizes, samples):
    grids = [f"c.g{i}=" + ",".join(str(v) for v in range(size)) for i, size in enumerate(sizes)]
    found = spec.points(grids, ["c.r=uniform(0,1)"], samples, seed=1)
    assert len(found) == math.prod(sizes) * samples
    draws = [point["c.r"] for point in found[:samples]]
    for start in range(0, len(found), samples):   # every grid point has the same draws
        assert [point["c.r"] for point in found[start:start + samples]] == draws
    assert len({tuple(sorted(point.items())) for point in found}) == len(found)


@pytest.mark.parametrize("grids, randoms, samples, fragment", [
    ([], [], None, "nothing to sweep"),
    (["c.v=1,2"], ["c.v=uniform(0,1)"], 3, "swept twice"),
    ([], ["c.v=uniform(0,1)"], None, "needs --samples"),
    (["c.v=1,2"], [], 3, "needs a --random"),
    ([], ["c.v=uniform(0,1)"], 0, "must be >= 1"),
])
def test_an_inconsistent_campaign_is_refused(grids, randoms, samples, fragment):
    with pytest.raises(ParameterError, match=fragment):
        spec.points(grids, randoms, samples)
