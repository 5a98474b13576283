"""The shipped half and whole vessel systems (one wave and one pontoon FMU per end, the vessel and MIMO LQR FMUs)
against the quarter loop they must contain and against the exact linear analysis (wavecat.vessel_analysis)."""

import numpy as np
import pytest

from wavecat.orchestrator.cosim import simulate_system
from wavecat.orchestrator.cosim.ssp import read_system
from wavecat.orchestrator.studies.shipped_systems import vessel_model
from wavecat.presets import PRESETS
from wavecat.vessel_analysis import record_rms
from wavecat.waves import SpectralSea

SCENARIO = PRESETS["paper-as-printed"]
QUARTER = {"vessel.zs_ddot": "vessel.acc_{}", "vessel.travel": "vessel.travel_{}", "vessel.zu": "vessel.zu_{}",
           "pontoon.F": "pontoon_{}.F", "controller.U_cmd": "controller.U_cmd_{}"}  # fmt: skip
"""The quarter loop's signals and their names at an end of the half or whole vessel's."""


def _run(systems_dir, name, stop_time, **values):
    system = read_system(systems_dir / f"{name}.ssd")
    r = simulate_system(system, stop_time=stop_time, start_values=values)
    assert r.error is None, r.error
    return r.data


@pytest.fixture(scope="module")
def quarter(systems_dir):
    return _run(systems_dir, "semi_active", 4.0)


def _same(q, d, ends):
    for qname, pattern in QUARTER.items():
        for end in ends:
            scale = np.abs(q[qname]).max()
            assert scale > 0 and np.abs(d[pattern.format(end)] - q[qname]).max() <= 1e-9 * scale, (qname, end)


def test_the_half_vessel_at_dynamic_index_one_is_the_quarter_loop_at_its_fore_end(systems_dir, quarter):
    """k_pitch = a (the shipped layout): the fore and aft struts move independently, and the MIMO LQR's gain splits
    into the quarter's; the fore end meets the quarter's record (the aft end meets it later)."""
    half = _run(systems_dir, "half_semi_active", 4.0)
    _same(quarter, half, ["fore"])
    assert np.abs(half["vessel.pitch"]).max() > 1e-4  # the aft end's later sea pitches the cabin


def test_the_whole_vessel_with_one_sea_at_every_end_is_the_quarter_loop_at_every_corner(systems_dir, quarter):
    ends = ("fore_port", "fore_starboard", "aft_port", "aft_starboard")
    whole = _run(systems_dir, "whole_semi_active", 4.0, **{f"wave_{e}": {"delay": 0.0} for e in ends})
    _same(quarter, whole, ends)
    assert np.abs(whole["vessel.pitch"]).max() < 1e-12 and np.abs(whole["vessel.roll"]).max() < 1e-12


@pytest.mark.long
def test_a_long_run_of_the_whole_vessel_in_a_bow_quartering_sea_meets_the_exact_rms_of_its_record(systems_dir):
    """Sea state 4 at 30 kn, 45 degrees off the bow, passive (the MIMO LQR FMU disabled: the exact analysis is of
    the continuous loop, the FMU's a sampled one): every end's WaveSource at its position, one seed. The run's RMS
    after its transient against `record_rms` of the same record (exact, linear), within three standard errors
    (batch means of 20 batches)."""
    ends = ("fore_port", "fore_starboard", "aft_port", "aft_starboard")
    values = {f"wave_{e}": {"heading": 45.0} for e in ends} | {"controller": {"enable": False}}
    data = _run(systems_dir, "whole_semi_active_comfort", 130.0, **values)
    exact = record_rms(vessel_model("whole", SCENARIO), SpectralSea.from_sea_state(4, heading=45.0), 1)
    keep = data["time"] >= 10.0
    for name in ("heave", "pitch", "roll", "acc_centre", "acc_bow", "acc_seat", "travel_fore_port",
                 "travel_aft_starboard", "pontoon_aft_port"):  # fmt: skip
        x = (
            data[f"vessel.{name}"]
            if f"vessel.{name}" in data.dtype.names
            else data["vessel.zu_aft_port"] - data["wave_aft_port.w"]
        )
        x = x[keep]
        rms = float(np.sqrt(np.mean(x**2)))
        batches = [np.mean(b**2) for b in np.array_split(x, 20)]
        se = np.std(batches, ddof=1) / np.sqrt(20) / (2 * rms)  # of the RMS, from that of the mean square
        assert abs(rms - exact[name]) <= 3 * se, (name, rms, exact[name], se)
        if name.startswith("acc_"):
            assert se < 0.05 * rms, (name, se / rms)  # the run is long enough to tell a 10 % error
    assert exact["roll"] > 0.2 * exact["pitch"]  # the quartering sea rolls the craft
