"""SSP 1.0 system files: the shipped systems, and malformed files rejected before simulation."""

import re
import zipfile

import pytest

from wavecat.orchestrator.cosim import SystemDescriptionError, read_system, write_ssd
from wavecat.orchestrator.studies.shipped_systems import SYSTEMS_DIR, write_systems
from wavecat.presets import PRESETS


def test_shipped_systems_are_current(tmp_path):
    fresh = write_systems(tmp_path)
    for path in fresh:
        shipped = SYSTEMS_DIR / path.name
        fix = "python -m wavecat.orchestrator.studies.shipped_systems"
        assert shipped.read_text() == path.read_text(), f"{shipped} is stale: {fix}"


def test_semi_active_system(systems_dir):
    s = read_system(systems_dir / "semi_active.ssd")
    assert s.base_step == 0.001 and s.start_time == 0.0 and s.stop_time == 60.0
    assert {n: c.decimation for n, c in s.components.items()} == {
        "wave": 1,
        "pontoon": 1,
        "vessel": 1,
        "controller": 10,
    }
    sc = PRESETS["paper-as-printed"]
    assert s.components["controller"].parameters["e1"] == sc.weights.e1
    assert s.components["controller"].parameters["R"] == sc.weights.R
    assert s.components["wave"].parameters["seed"] == 1 and s.components["vessel"].parameters["zs_start"] == 0.0
    assert {str(c) for c in s.connections} >= {"controller.U_cmd -> pontoon.U_cmd", "pontoon.F -> vessel.F"}
    single = read_system(systems_dir / "semi_active_single_rate.ssd")
    assert single.components["controller"].decimation == 1
    passive = read_system(systems_dir / "passive.ssd")
    assert set(passive.components) == {"wave", "pontoon", "vessel"}


def test_zipped_ssp(systems_dir, fmu_dir, tmp_path):
    text = (systems_dir / "passive.ssd").read_text()
    archive = tmp_path / "passive.ssp"
    with zipfile.ZipFile(archive, "w") as z:
        z.writestr("SystemStructure.ssd", text)  # absolute FMU sources
    s = read_system(archive)
    assert set(s.components) == {"wave", "pontoon", "vessel"}


def _variant(systems_dir, tmp_path, old, new, count=1):
    text = (systems_dir / "semi_active.ssd").read_text()
    assert text.count(old) >= count, old
    path = tmp_path / "bad.ssd"
    path.write_text(text.replace(old, new, count))
    return path


@pytest.mark.parametrize(
    "old, new, element, problem",
    [
        ('endElement="pontoon" endConnector="U_cmd"', 'endElement="pontoom" endConnector="U_cmd"',
         "Connection controller.U_cmd -> pontoom.U_cmd", "unknown component 'pontoom'"),
        ('startConnector="U_cmd"', 'startConnector="U_command"', "Connection controller.U_command", "has no variable"),
        ('<osp:StepSizeHint value="0.01" />', '<osp:StepSizeHint value="0.0025" />', "Component 'controller'",
         "not a positive integer multiple of the base step"),
        ("<ssd:Connections>",
         '<ssd:Connections><ssd:Connection startElement="vessel" startConnector="zs" endElement="pontoon" '
         'endConnector="zu"/>', "Connection vessel.zu -> pontoon.zu",
         "input pontoon.zu is already driven by vessel.zs -> pontoon.zu"),
        ('startElement="pontoon" startConnector="F" endElement="vessel" endConnector="F"',
         'startElement="pontoon" startConnector="F" endElement="vessel" endConnector="ms"',
         "Connection pontoon.F -> vessel.ms", "is a parameter, not an input"),
        ('<ssv:Parameter name="seed">\n                    <ssv:Integer value="1" />',
         '<ssv:Parameter name="seed">\n                    <ssv:Real value="1.5" />',
         "Component 'wave' parameter 'seed'", "type mismatch: Real value for a Integer"),
        ('<ssv:Parameter name="kp">', '<ssv:Parameter name="kq">', "Component 'pontoon' parameter 'kq'",
         "has no such variable"),
        ('baseStepSize="0.001"', 'baseStepSize="fast"', "osp:FixedStepAlgorithm", "is not a number"),
        ('WaveSource.fmu"', 'WaveSourceX.fmu"', "Component 'wave'", "not found"),
        ("</ssd:SystemStructureDescription>", "", "XML", "no element found"),
    ],
)  # fmt: skip
def test_malformed_files_fail_with_one_message(systems_dir, tmp_path, old, new, element, problem):
    path = _variant(systems_dir, tmp_path, old, new)
    with pytest.raises(SystemDescriptionError) as info:
        read_system(path)
    msg = str(info.value)
    assert msg.startswith(f"{path}: "), msg
    assert element in msg and problem in msg, msg
    assert "\n" not in msg


def test_type_mismatch_and_direction(fmu_dir, counter_fmu, tmp_path):
    comps = [("count", str(counter_fmu), 0.001, {}), ("pontoon", f"{fmu_dir}/PontoonGasSpring.fmu", 0.001, {})]
    path = write_ssd(tmp_path / "t.ssd", "t", comps, [("count", "n", "pontoon", "w")], 0.001, 1.0)
    with pytest.raises(SystemDescriptionError, match=re.escape("count.n -> pontoon.w: type mismatch: Integer output")):
        read_system(path)
    path = write_ssd(tmp_path / "u.ssd", "u", comps, [("count", "y", "pontoon", "F")], 0.001, 1.0)
    with pytest.raises(SystemDescriptionError, match="pontoon.F is an output, not an input"):
        read_system(path)


def test_missing_file():
    with pytest.raises(SystemDescriptionError, match="does not exist"):
        read_system("no/such/system.ssd")


@pytest.mark.parametrize(
    "edit, needle",
    [
        (
            lambda t: t.replace('baseStepSize="0.001"', 'baseStepSize="5e-324"'),
            "baseStepSize = 5e-324 s must be >= 1e-09 s",
        ),
        (
            lambda t: t.replace('<osp:StepSizeHint value="0.01"', '<osp:StepSizeHint value="1e300"', 1),
            "StepSizeHint 1e+300",
        ),
        (lambda t: t.replace('source="', 'source="' + "x/" * 2100, 1), "source 'x/x/x/"),
        (lambda t: t.replace('<ssv:Integer value="1"', '<ssv:Integer value="4294967297"', 1), "FMI Integer range"),
    ],
)
def test_extreme_system_files_are_description_errors(systems_dir, tmp_path, edit, needle):
    text = (systems_dir / "semi_active.ssd").read_text()
    changed = edit(text)
    assert changed != text  # the edit applies to the shipped file
    path = tmp_path / "extreme.ssd"
    path.write_text(changed)
    with pytest.raises(SystemDescriptionError) as info:
        read_system(path)
    assert needle in str(info.value), str(info.value)
