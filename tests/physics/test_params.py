"""Table 1 and parameter validation: bad values raise ParameterError naming field, value and range."""

import dataclasses
import math

import pytest

from wavecat.params import (
    Interval,
    LqrWeights,
    ParameterError,
    Scenario,
    VesselParams,
    WaveParams,
    field_info,
)


def test_table1_defaults():
    p = VesselParams()
    assert (p.ms, p.mu, p.ks, p.bs, p.kp) == (13.5, 36.0, 4500.0, 294.0, 16000.0)


@pytest.mark.parametrize(
    "cls, name",
    [(VesselParams, n) for n in ("ms", "mu", "ks", "bs", "kp")]
    + [(WaveParams, n) for n in ("f0", "G0", "v")]
    + [(LqrWeights, "R")],
)
@pytest.mark.parametrize("bad", [0.0, -1.5, math.nan, math.inf, -math.inf])
def test_positive_fields_reject(cls, name, bad):
    with pytest.raises(ParameterError) as info:
        cls(**{name: bad})
    err = info.value
    assert isinstance(err, ValueError)
    assert err.field == name
    msg = str(err)
    assert f"{cls.__name__}.{name}" in msg
    assert repr(bad) in msg
    assert "(0, inf)" in msg


@pytest.mark.parametrize("name", ["e1", "e2", "e3"])
def test_weights_nonnegative(name):
    assert getattr(LqrWeights(**{name: 0.0}), name) == 0.0
    with pytest.raises(ParameterError, match=r"\[0, inf\)"):
        LqrWeights(**{name: -1e-9})


@pytest.mark.parametrize("bad", ["abc", None, True, [1.0]])
def test_non_numbers_rejected(bad):
    with pytest.raises(ParameterError, match="VesselParams.ms"):
        VesselParams(ms=bad)


def test_numeric_strings_and_ints_become_floats():
    p = VesselParams(ms=14, kp="20000")
    assert isinstance(p.ms, float) and p.kp == 20000.0


def test_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        VesselParams().ms = 1.0


def test_scenario_replace_routes_fields_and_rejects_unknown():
    sc = Scenario().replace(kp=20000.0, f0=0.5, e1=3.0, R=0.1)
    assert (sc.vessel.kp, sc.wave.f0, sc.weights.e1, sc.weights.R) == (20000.0, 0.5, 3.0, 0.1)
    assert Scenario().vessel.kp == 16000.0  # original untouched
    with pytest.raises(TypeError, match="unknown scenario parameter 'kq'"):
        Scenario().replace(kq=1.0)
    with pytest.raises(ParameterError, match="VesselParams.kp"):
        Scenario().replace(kp=-1.0)


def test_interval():
    closed = Interval(0.0, 1.0, lo_closed=True, hi_closed=True)
    assert 0.0 in closed and 1.0 in closed and 1.1 not in closed and math.nan not in closed
    assert str(closed) == "[0, 1]"
    assert 0.0 not in Interval(0.0) and str(Interval(0.0)) == "(0, inf)"


def test_field_table_covers_every_field_with_unit_and_doc():
    rows = field_info()
    names = [r["name"] for r in rows]
    expected = [f.name for c in (VesselParams, WaveParams, LqrWeights) for f in dataclasses.fields(c)]
    assert names == expected
    assert all(r["unit"] and r["doc"] for r in rows)
