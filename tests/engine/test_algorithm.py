"""The plans of the schedules as pure data (cosim/algorithm.py): built from a system whose model descriptions
are stubs, no FMU loaded, and checked against the timing the docs draw (docs/coupling.md)."""

from pathlib import Path
from types import SimpleNamespace as NS

import pytest

from wavecat.orchestrator.cosim import plan
from wavecat.orchestrator.cosim.algorithm import FEEDTHROUGH, STATE, Op
from wavecat.orchestrator.cosim.ssp import Component, Connection, System


def _md(outputs: dict[str, bool]):
    """A model description stub: outputs by name, True where it feeds through from an input."""
    return NS(outputs=[NS(variable=NS(name=n), dependencies=[1] if ft else []) for n, ft in outputs.items()])


def _loop(controller_decimation: int) -> System:
    """wave -> pontoon -> vessel -> controller -> pontoon, as the shipped semi-active loop: the pontoon's force
    feeds through from its inputs, the controller's command from its states; wave and vessel are state-only."""
    comps = {
        "wave": Component("wave", Path("w.fmu"), 0.001, model_description=_md({"w": False})),
        "pontoon": Component("pontoon", Path("p.fmu"), 0.001, model_description=_md({"F": True})),
        "vessel": Component("vessel", Path("v.fmu"), 0.001, model_description=_md({"zs": False, "zu": False})),
        "controller": Component("controller", Path("c.fmu"), 0.001 * controller_decimation,
                                decimation=controller_decimation, model_description=_md({"U": True})),
    }  # fmt: skip
    cons = [Connection("wave", "w", "pontoon", "w"), Connection("vessel", "zu", "pontoon", "zu"),
            Connection("pontoon", "F", "vessel", "F"), Connection("vessel", "zs", "controller", "zs"),
            Connection("controller", "U", "pontoon", "U")]  # fmt: skip
    return System("loop", Path("loop.ssd"), 0.001, 0.0, 1.0, comps, cons)


def test_zero_delay_serves_feedthrough_sources_first_and_leads_with_the_state_gets():
    p = plan(_loop(1), "zero-delay")
    # the controller's U feeds through into the pontoon's F, and F into the vessel: sources first
    assert p.order == ("wave", "controller", "pontoon", "vessel")
    i = {n: k for k, n in enumerate(p.order)}
    assert p.outputs[i["vessel"]] == (("zu", "zs"), ()) and p.outputs[i["pontoon"]] == ((), ("F",))
    (phase,) = p.phases  # single-rate: one phase
    assert phase.lead == 2 and phase.ops[:2] == (Op("get", i["wave"], STATE), Op("get", i["vessel"], STATE))
    assert phase.ops[2:] == (Op("set", i["controller"]), Op("get", i["controller"], FEEDTHROUGH),
                             Op("set", i["pontoon"]), Op("get", i["pontoon"], FEEDTHROUGH),
                             Op("set", i["vessel"]))  # fmt: skip
    assert phase.steps == (0, 1, 2, 3)
    # the pontoon's inputs: w from the wave, zu from the vessel, U from the controller's feedthrough buffer
    assert sorted(p.routes[i["pontoon"]]) == [(0, i["wave"], STATE, 0), (1, i["vessel"], STATE, 0),
                                              (2, i["controller"], FEEDTHROUGH, 0)]  # fmt: skip


def test_a_slower_controller_makes_phases_that_step_it_only_every_tenth_base_step():
    p = plan(_loop(10), "zero-delay")
    i = {n: k for k, n in enumerate(p.order)}
    assert len(p.phases) == 10
    stepped = [k for k, ph in enumerate(p.phases) if i["controller"] in ph.steps]
    assert stepped == [0]
    assert all(Op("set", i["controller"]) not in ph.ops for ph in p.phases[1:])  # inputs only where it steps


def test_jacobi_reads_everything_before_it_sets_anything():
    p = plan(_loop(1), "jacobi")
    (phase,) = p.phases
    gets = [op for op in phase.ops if op.what == "get"]
    assert phase.lead == len(gets) == 4 and all(op.what == "get" for op in phase.ops[: phase.lead])
    assert all(op.what == "set" for op in phase.ops[phase.lead :])


@pytest.mark.parametrize("schedule", ["zero-delay", "jacobi"])
def test_the_record_plan_copies_exactly_what_the_leading_gets_read(schedule):
    p = plan(_loop(10), schedule)
    cols = ["wave.w", "vessel.zu", "vessel.zs", "pontoon.F", "controller.U"]
    i = {n: k for k, n in enumerate(p.order)}
    rp = p.record_plan(cols, 2)  # a phase in which the controller did not step one base step ago
    shared = {cols[c - 1] for c, *_ in rp.shared}
    fetched = {f"{p.order[comp]}.{v}" for comp, items in rp.fetched for _, v in items}
    # zero-delay leads with the state-only outputs; jacobi with every output of what stepped
    want = {"wave.w", "vessel.zu", "vessel.zs"} | ({"pontoon.F"} if schedule == "jacobi" else set())
    assert shared == want and fetched == set(cols) - want
    assert all((comp, kind) in {(op.component, op.kind) for op in p.phases[2].ops[: p.phases[2].lead]}
               for _, comp, kind, _ in rp.shared)  # fmt: skip
    if schedule == "jacobi":  # where the controller stepped one base step ago, its command is read too: shared
        assert "controller.U" in {cols[c - 1] for c, *_ in p.record_plan(cols, 1).shared}
    everything = p.record_plan(cols, None)
    assert everything.shared == () and sum(len(items) for _, items in everything.fetched) == len(cols)
    assert i["controller"] in {comp for comp, _ in rp.fetched}


def test_the_cached_schedules_transfer_each_connection_at_the_lcm_of_its_ends():
    p = plan(_loop(10), "libcosim")
    periods = {(p.order[s], p.order[d]): period for period, s, _, d, _ in p.links}
    assert periods[("wave", "pontoon")] == 1 and periods[("vessel", "controller")] == 10
    assert periods[("controller", "pontoon")] == 10 and not p.ecos and plan(_loop(1), "ecos").ecos
