"""`wavecat export`: one self-contained .ssp that validates, reads back, and runs as the loose .ssd does."""

from __future__ import annotations

import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest

from wavecat.orchestrator.cosim import export_ssp, read_system, schema_problems, simulate_system
from wavecat.orchestrator.cosim.ssp import FMU_TYPE, NS
from wavecat.orchestrator.cosim.third_party import run_in_subprocess

SYSTEMS = ("passive", "semi_active", "semi_active_single_rate")


@pytest.fixture(scope="module")
def archives(systems_dir, tmp_path_factory):
    out = tmp_path_factory.mktemp("ssp")
    return {name: export_ssp(systems_dir / f"{name}.ssd", out / f"{name}.ssp") for name in SYSTEMS}


@pytest.mark.parametrize("name", SYSTEMS)
def test_the_archive_is_self_contained_and_valid(archives, systems_dir, name):
    path = archives[name]
    assert schema_problems(path) == []  # fmpy's SSP 1.0 XSDs
    loose = read_system(systems_dir / f"{name}.ssd")
    with zipfile.ZipFile(path) as z:
        names = set(z.namelist())
        root = ET.fromstring(z.read("SystemStructure.ssd"))
        fmus = {n: z.read(n) for n in names if n.startswith("resources/")}
    assert names == {"SystemStructure.ssd", *(f"resources/{c.source.name}" for c in loose.components.values())}
    for c in loose.components.values():  # the FMUs themselves, byte for byte
        assert fmus[f"resources/{c.source.name}"] == c.source.read_bytes()
    comps = root.findall("ssd:System/ssd:Elements/ssd:Component", NS)
    assert [c.get("name") for c in comps] == list(loose.components)
    assert all(c.get("source") == f"resources/{loose.components[c.get('name')].source.name}" for c in comps)
    assert all(c.get("type") == FMU_TYPE for c in comps)
    hints = [c.find("ssd:Annotations/ssc:Annotation/osp:StepSizeHint", NS).get("value") for c in comps]
    assert [float(h) for h in hints] == [c.step for c in loose.components.values()]
    algo = root.find("ssd:DefaultExperiment/ssd:Annotations/ssc:Annotation/osp:Algorithm/osp:FixedStepAlgorithm", NS)
    assert float(algo.get("baseStepSize")) == loose.base_step
    assert float(root.find("ssd:DefaultExperiment", NS).get("stopTime")) == loose.stop_time


@pytest.mark.parametrize("name", SYSTEMS)
def test_the_archive_reads_back_to_the_same_system(archives, systems_dir, name):
    a, b = read_system(systems_dir / f"{name}.ssd"), read_system(archives[name])
    assert (a.name, a.base_step, a.start_time, a.stop_time, a.connections) == (
        b.name, b.base_step, b.start_time, b.stop_time, b.connections)  # fmt: skip
    for (na, ca), (nb, cb) in zip(a.components.items(), b.components.items(), strict=True):
        assert (na, ca.step, ca.decimation, ca.parameters) == (nb, cb.step, cb.decimation, cb.parameters)
        assert type(ca.parameters) is type(cb.parameters)
        assert {k: type(v) for k, v in ca.parameters.items()} == {k: type(v) for k, v in cb.parameters.items()}


def test_fmpys_own_ssp_reader_loads_it(archives):
    from fmpy.ssp.ssd import read_ssd

    ssd = read_ssd(str(archives["semi_active"]), validate=True)
    assert [e.name for e in ssd.system.elements] == ["wave", "pontoon", "vessel", "controller"]
    assert all(e.source.startswith("resources/") for e in ssd.system.elements)


@pytest.mark.parametrize("name", SYSTEMS)
def test_the_archive_runs_as_the_loose_ssd_bit_for_bit(archives, systems_dir, name):
    loose = simulate_system(read_system(systems_dir / f"{name}.ssd"), stop_time=1.0).data
    packed = simulate_system(read_system(archives[name]), stop_time=1.0).data
    assert loose.dtype.names == packed.dtype.names
    for col in loose.dtype.names:
        assert np.array_equal(loose[col], packed[col]), col


@pytest.mark.hosts  # third-party hosts: make test-hosts
@pytest.mark.parametrize("engine", ["libcosim", "ecos"])
def test_the_archive_runs_in_libcosim_and_ecos_as_the_loose_ssd(archives, systems_dir, engine):
    cols = ["vessel.zs_ddot", "vessel.zu", "pontoon.F", "controller.U_cmd"]
    loose = run_in_subprocess(engine, systems_dir / "semi_active.ssd", 1.0, cols)
    packed = run_in_subprocess(engine, archives["semi_active"], 1.0, cols)
    for col in cols:
        assert np.array_equal(loose[col], packed[col], equal_nan=True), col
