"""`fmpy simulate` runs each FMU with its defaults; the bundled wavecat runs without an installed one."""

import csv
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from wavecat.params import WaveParams
from wavecat.waves import stationary_variance

FMPY = str(Path(sys.executable).with_name("fmpy"))


def _simulate(fmu: Path, out: Path, *args: str) -> dict[str, np.ndarray]:
    proc = subprocess.run([FMPY, "simulate", str(fmu), "--output-file", str(out), *args],
                          capture_output=True, text=True)  # fmt: skip
    assert proc.returncode == 0, proc.stdout + proc.stderr  # includes a clean process exit
    rows = list(csv.reader(out.open()))
    header = [h.strip('"') for h in rows[0]]
    data = np.array(rows[1:], dtype=float)
    return {h: data[:, i] for i, h in enumerate(header)}


def test_wave_source_default_run(fmu_dir, tmp_path):
    r = _simulate(fmu_dir / "WaveSource.fmu", tmp_path / "w.csv")
    assert r["time"][-1] == pytest.approx(60.0)
    std = np.sqrt(stationary_variance(WaveParams()))
    assert 0.3 * std < np.std(r["w"]) < 2.0 * std  # a random sea of the documented size


def test_vessel_plant_released_from_offset(fmu_dir, tmp_path):
    r = _simulate(fmu_dir / "VesselPlant.fmu", tmp_path / "v.csv")
    assert r["zs"][0] == pytest.approx(0.01) and r["travel"][0] == pytest.approx(0.01)
    assert abs(r["travel"][-1]) < 1e-5  # the suspension oscillation has died out after 3 s
    # with F = 0 the momentum is conserved: the centre of mass stays where it started
    com = (13.5 * r["zs"] + 36.0 * r["zu"]) / 49.5
    np.testing.assert_allclose(com, 13.5 * 0.01 / 49.5, rtol=1e-9)


def test_whole_vessel_plant_released_from_a_heave_pitch_and_roll_offset(fmu_dir, tmp_path):
    """With every pontoon force 0 nothing acts on the vessel from outside: its momentum and its angular momenta
    about the centre stay zero, so the centre of mass and the mass-weighted attitudes stay where they started
    (4 ms heave + mu sum zu, I theta + mu sum x_i zu_i, I phi + mu sum y_i zu_i; the struts at x = +-0.6 m,
    y = +-0.5047 m, the cabin 4 ms with radii of gyration 0.6 m and 0.5283 m: docs/vessels.md)."""
    out = tmp_path / "v.csv"
    r = _simulate(fmu_dir / "WholeVesselPlant.fmu", out, "--start-values", "pitch_start", "0.01", "roll_start", "0.02")
    ms, mu, a, b = 13.5, 36.0, 0.6, 2.06 / 4.9 * 1.2
    m, k_pitch, k_roll = 4 * ms, 0.6, 0.35 * (2 * b + 0.5)
    ends = {"fore_port": (a, b), "fore_starboard": (a, -b), "aft_port": (-a, b), "aft_starboard": (-a, -b)}
    heave = m * r["heave"] + mu * sum(r[f"zu_{e}"] for e in ends)
    pitch = m * k_pitch**2 * r["pitch"] + mu * sum(x * r[f"zu_{e}"] for e, (x, _) in ends.items())
    roll = m * k_roll**2 * r["roll"] + mu * sum(y * r[f"zu_{e}"] for e, (_, y) in ends.items())
    np.testing.assert_allclose(heave, m * 0.01, rtol=1e-9)
    np.testing.assert_allclose(pitch, m * k_pitch**2 * 0.01, rtol=1e-9)
    np.testing.assert_allclose(roll, m * k_roll**2 * 0.02, rtol=1e-9)
    assert abs(r["pitch"][-1] - r["pitch"][0]) > 1e-3  # and the struts did move
    # the bow (x = 1.2 m) moves with heave and pitch: z + x theta at small angles
    np.testing.assert_allclose(r["acc_bow"], r["heave_acc"] + 1.2 * r["pitch_acc"], rtol=1e-9, atol=1e-12)


EXAMPLES = Path(__file__).resolve().parents[2] / "fmus" / "examples"


def _read_input(path: Path) -> dict[str, np.ndarray]:
    rows = list(csv.reader(path.open()))
    data = np.array(rows[1:], dtype=float)
    return {h: data[:, i] for i, h in enumerate(rows[0])}


@pytest.mark.parametrize("name", ["PontoonGasSpring", "LqrController"])
def test_defaults_alone_run(fmu_dir, tmp_path, name):
    r = _simulate(fmu_dir / f"{name}.fmu", tmp_path / "d.csv")
    assert r["time"][-1] == pytest.approx(10.0) and np.all(np.isfinite(np.column_stack(list(r.values()))))


def test_pontoon_force_for_the_example_input_file(fmu_dir, tmp_path):
    path = EXAMPLES / "pontoon_input.csv"  # the README's command
    u = _read_input(path)
    r = _simulate(fmu_dir / "PontoonGasSpring.fmu", tmp_path / "p.csv", "--input-file", str(path),
                  "--output-interval", "0.1")  # fmt: skip
    # fmpy records after doStep, before it sets the next inputs: a feedthrough output recorded at
    # t_k was computed from the inputs of t_(k-1) (and at t = 0 from those of t = 0)
    t_in = np.maximum(r["time"] - 0.1, 0.0)
    w, zu, U = (np.interp(t_in, u["time"], u[k]) for k in ("w", "zu", "U_cmd"))
    np.testing.assert_allclose(r["F"], -16000.0 * (zu - w) + U, atol=1e-9)
    np.testing.assert_allclose(r["U_act"], U, atol=1e-12)


def test_controller_minus_k_x_for_the_example_input_file(fmu_dir, tmp_path):
    from wavecat.lqr import lqr_design
    from wavecat.params import LqrWeights
    from wavecat.plant import STATES, state_space

    K = lqr_design(state_space(), LqrWeights()).K.ravel()
    path = EXAMPLES / "controller_input.csv"
    u = _read_input(path)
    r = _simulate(fmu_dir / "LqrController.fmu", tmp_path / "c.csv", "--input-file", str(path),
                  "--output-interval", "0.5")  # fmt: skip
    t_in = np.maximum(r["time"] - 0.5, 0.0)  # recorded one communication step after its inputs
    x = np.column_stack([np.interp(t_in, u["time"], u[s]) for s in STATES])
    np.testing.assert_allclose(r["U_cmd"], -(x @ K), rtol=1e-9, atol=1e-9)
    assert np.abs(r["U_cmd"]).max() > 10.0  # a meaningful force, not zeros


BARE = textwrap.dedent(
    """
    import importlib.util, sys
    sys.meta_path = [f for f in sys.meta_path if "editable" not in repr(f).lower()]
    sys.path = [p for p in sys.path if "pysrc" not in p]
    assert importlib.util.find_spec("wavecat") is None, "wavecat must not be importable here"
    from fmpy import simulate_fmu
    fmus = sys.argv[1]
    r = simulate_fmu(fmus + "/VesselPlant.fmu", stop_time=1.0, output_interval=1e-3)
    w = simulate_fmu(fmus + "/WaveSource.fmu", stop_time=1.0, output_interval=1e-2)
    c = simulate_fmu(fmus + "/LqrController.fmu", stop_time=0.1, output_interval=1e-2)
    import wavecat
    print(wavecat.__file__)
    print(r["zs"][0], len(w), c["U_cmd"][-1])
    """
)


def test_fmus_run_with_their_bundled_wavecat(fmu_dir, tmp_path):
    proc = subprocess.run([sys.executable, "-c", BARE, str(fmu_dir)], capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    where, values = proc.stdout.splitlines()[-2:]
    assert "/resources/wavecat/__init__.py" in where  # imported from inside an extracted FMU
    assert values.split()[0] == "0.01"
