"""The shipped systems (orchestrator/systems/*.ssd), generated from the scenario presets.

- ``passive.ssd``: wave -> pontoon -> vessel (the passive suspension, U = 0).
- ``semi_active.ssd``: wave -> pontoon -> vessel -> controller -> pontoon. The vessel, the pontoon
  and the wave run at 1 ms and the LQR controller at 10 ms: the mechanical modes (2.5 and 6.5 Hz)
  need a fine step for an explicit force coupling, and a semi-active valve controller samples far
  slower than that. 10 ms is 15 samples per period of the fastest closed-loop mode.
- ``semi_active_single_rate.ssd``: the same with the controller at 1 ms.
- ``semi_active_output.ssd``: semi-active with output feedback: the controller reads the cabin's accelerometer,
  the strut's travel and the pontoon's pressure (as its deflection) and estimates the state with a Kalman filter
  (LQG); nothing connects the wave to it.
- ``semi_active_strut.ssd``, ``semi_active_strut_output.ssd``: the controller's force in the suspension strut
  (the vessel's ``U_strut``) instead of the pontoon's air, the LQR (and the filter) designed for it
  (`wavecat.plant.FORCE_AT`); with state and with output feedback.
- ``passive_comfort.ssd``, ``semi_active_comfort.ssd``: passive and semi-active with a ComfortMeter
  on the cabin acceleration, in sea state 4 met head on at 30 kn (a spectral sea at full scale,
  Froude-scaled to the model; `wavecat seastate` sets other seas).

Parameter values come from a preset (default `paper-as-printed`); FMU sources are relative to the
files (``../../build/fmus/<Name>.fmu``, built by ``make fmus``), and wavecat's reader resolves them
through `wavecat.orchestrator.fmubuild.fmu_home` (an installed package's own FMUs, $WAVECAT_FMU_DIR). ``python -m
wavecat.orchestrator.studies.shipped_systems`` rewrites them; a test checks that the shipped files are current.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, NamedTuple

from wavecat.craft import get_craft
from wavecat.damper import check_strut_actuator
from wavecat.estimator import FEEDBACK, design_wave
from wavecat.params import InvalidValue, Scenario
from wavecat.plant import FORCE_AT
from wavecat.plant import check_force_at as plant_force_at
from wavecat.presets import DEFAULT_PRESET, PRESETS
from wavecat.spectra import DEFAULT_SCALE
from wavecat.vessels import KINDS, LAYOUT_FIELDS, MODEL_LENGTH, Layout, VesselModel, craft_points, eq3_delays
from wavecat.waves import END_FIELDS, WAVE_MODEL_NUMBERS, FilteredWhiteNoise, SpectralSea, WaveModel

from ..cosim import write_ssd
from ..fmubuild.fmu_home import fmu_dir
from ..fmubuild.registry import by_component
from ..fmubuild.sources import SHIPPED_PREFIX, SYSTEMS_DIR

__all__ = ["SYSTEMS_DIR", "BASE_STEP", "CONTROLLER_STEP", "WAVE_SEED", "FORCE_AT", "components", "start_values",
           "connections", "system_name", "vessel_model", "write_systems"]  # fmt: skip

FMU_PREFIX = str(SHIPPED_PREFIX)
BASE_STEP = 0.001
CONTROLLER_STEP = 0.01
STOP_TIME = 60.0
WAVE_SEED = 1
SENSOR_SEED = 2
"""The noise seed of the quarter vessel's sensors (CraftSensors' default); the half and whole vessel's ends take
SENSOR_SEED, SENSOR_SEED + 1, ... in the order of their ends."""


def _source(fmu_prefix: str, component: str) -> str:
    return f"{fmu_prefix}/{by_component(component).name}.fmu"


def _wave_parameters(scenario: Scenario, sea: WaveModel | None) -> dict[str, Any]:
    """The quarter vessel's one end sits at the origin: its systems bind none of `END_FIELDS`."""
    if sea is None:  # the paper's eq (3) with the scenario's f0, G0, v (the .ssd files keep wave_model at its default)
        params = FilteredWhiteNoise(scenario.wave).parameters()
    else:  # the model by name, and by number for a host that passes no String (OMSimulator 3.0)
        params = {"wave_model": sea.kind, "wave_model_number": WAVE_MODEL_NUMBERS[sea.kind], **sea.parameters()}
    return {k: v for k, v in params.items() if k not in END_FIELDS}


def check_force_at(force_at: str, kind: str = "quarter") -> None:
    """`force_at` is one of `FORCE_AT` (every vessel of section 2.1 has it: one force per end); `InvalidValue` naming
    it otherwise."""
    plant_force_at(force_at)


def strut_actuator_values(strut_actuator: str, force_at: str) -> dict[str, dict[str, Any]]:
    """The start values, by role, that make the strut's actuator `strut_actuator` (`wavecat.damper.STRUT_ACTUATORS`):
    none for the active one; a controllable damper's on the vessel (which gives only the force that takes energy
    out) and on the controller (whose command and filter follow the damper's law). A damper needs the force in the
    strut (`force_at`); `InvalidValue` naming it otherwise. The actuator is a parameter, not a system of its own:
    the systems' connections are the same."""
    check_strut_actuator(strut_actuator)
    if strut_actuator == "active":
        return {}
    if force_at != "strut":
        raise InvalidValue("strut_actuator", strut_actuator, "active with the force on the pontoon (a damper acts "
                           "in the strut: force_at strut)")  # fmt: skip
    return {"vessel": {"strut_actuator": strut_actuator}, "controller": {"dissipative": True}}


def merge_values(*parts: dict[str, dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Start values {component or role: {variable: value}} merged variable by variable, the later parts winning."""
    out: dict[str, dict[str, Any]] = {}
    for part in parts:
        for comp, vals in part.items():
            out.setdefault(comp, {}).update(vals)
    return out


def system_name(kind: str = "quarter", controlled: bool = True, *, feedback: str = "state",
                force_at: str = "pontoon", comfort: bool = False) -> str:  # fmt: skip
    """The shipped system of a vessel (`wavecat.vessels.KINDS`), controlled or passive, its controller's feedback
    and force, with a ComfortMeter or not: ``[half_|whole_]passive|semi_active[_strut][_output][_comfort]``."""
    check_feedback(feedback, kind)
    check_force_at(force_at, kind)
    name = "" if kind == "quarter" else f"{kind}_"
    if not controlled:
        name += "passive"
    else:
        name += "semi_active" + ("_strut" if force_at == "strut" else "") + ("_output" if feedback == "output" else "")
    return name + ("_comfort" if comfort else "")


def check_feedback(feedback: str, kind: str = "quarter") -> None:
    """`feedback` is one of `FEEDBACK` (every vessel of section 2.1 has both: the sensors at every end); `InvalidValue`
    naming it otherwise."""
    if feedback not in FEEDBACK:
        raise InvalidValue("feedback", feedback, f"one of {', '.join(FEEDBACK)}")


def components(
    scenario: Scenario,
    controller_step: float | None,
    fmu_prefix: str = FMU_PREFIX,
    *,
    sea: WaveModel | None = None,
    comfort: bool = False,
    kind: str = "quarter",
    feedback: str = "state",
    force_at: str = "pontoon",
) -> list[tuple[str, str, float, dict]]:
    """(name, source, step, parameters) of the system; no controller when controller_step is None.

    `sea`: the wave model (default: eq 3 with the scenario's wave); `comfort`: a ComfortMeter on the
    cabin acceleration (the half and whole vessel's: at the crew seat), at the sea's Froude scale (1 for a
    full-scale craft). A full-scale craft's scenario (`wavecat.craft.CRAFTS`) puts its own pontoon (radius,
    half length, weight, water) in. `kind`: the vessel of section 2.1 (`wavecat.vessels.KINDS`); the half
    and whole vessel have one wave and one pontoon per end (`_end_components`). `feedback`: the controller's,
    ``state`` (the paper's full state) or ``output`` (the craft's sensors through a Kalman filter designed for
    the controller's step; the half and whole vessel: one CraftSensors per end, ``sensors_<end>``). `force_at`:
    where the controller's force acts (`FORCE_AT`: in the pontoon's air, or in the strut; one per end).
    """
    check_feedback(feedback, kind)
    check_force_at(force_at, kind)
    v = scenario.vessel
    pontoon = {"kp": v.kp}
    craft = get_craft(scenario.name)
    if craft is not None:  # a full-scale craft stands on its own pontoon (its radiation table is made for it)
        pontoon.update(radius=craft.radius, length=craft.half_length, static_load=craft.weight,
                       water_density=craft.rho)  # fmt: skip
    strut = {} if craft is None else _strut(craft)
    if kind != "quarter":
        return _end_components(vessel_model(kind, scenario), scenario, controller_step, fmu_prefix, sea, comfort,
                               pontoon, strut, feedback, force_at)  # fmt: skip
    comps = [
        ("wave", _source(fmu_prefix, "wave"), BASE_STEP, {**_wave_parameters(scenario, sea), "seed": WAVE_SEED}),
        ("pontoon", _source(fmu_prefix, "pontoon"), BASE_STEP, pontoon),
        (
            "vessel",
            _source(fmu_prefix, "vessel"),
            BASE_STEP,
            {"ms": v.ms, "mu": v.mu, "ks": v.ks, "bs": v.bs, **strut, "zs_start": 0.0},
        ),  # fmt: skip
    ]
    if controller_step is not None:
        design = {**_design(scenario), **_control(scenario, controller_step, sea, feedback, force_at)}
        if feedback == "output":
            comps.append(
                ("sensors", _source(fmu_prefix, "sensors"), controller_step, {"sample_period": controller_step})
            )
        comps.append(("controller", _source(fmu_prefix, "controller"), controller_step, design))
    if comfort:
        scale = getattr(sea, "scale", DEFAULT_SCALE if craft is None else 1.0)
        comps.append(("comfort", _source(fmu_prefix, "comfort"), BASE_STEP, {"scale": scale}))
    return comps


def _design(scenario: Scenario) -> dict[str, float]:
    """The controller's design model: the weights, Table 1 and the wave's corner frequency f0."""
    v, w, e = scenario.vessel, scenario.wave, scenario.weights
    return {"e1": e.e1, "e2": e.e2, "e3": e.e3, "R": e.R, "ms": v.ms, "mu": v.mu, "ks": v.ks, "bs": v.bs, "kp": v.kp,
            "f0": w.f0}  # fmt: skip


def _control(scenario: Scenario, controller_step: float, sea: WaveModel | None, feedback: str,
             force_at: str) -> dict[str, Any]:  # fmt: skip
    """The controller's start values beside its design model's: where its force acts (when not the paper's) and,
    with output feedback, the Kalman filter's period and the wave's intensity (its process noise)."""
    out: dict[str, Any] = {} if force_at == "pontoon" else {"force_at": force_at}
    if feedback == "output":
        w = scenario.wave
        filt = w if sea is None else design_wave(w, sea.variance())
        out.update(feedback="output", sample_period=controller_step, G0=filt.G0, v=filt.v)
    return out


def _strut(craft) -> dict[str, Any]:
    """The vessel FMU's stroke and end stops of a full-scale craft (`wavecat.craft.Craft.end_stops`)."""
    stops = craft.end_stops()
    return {"end_stops": True, "stroke": stops.stroke, "stop_stiffness": stops.stiffness,
            "stop_damping": stops.damping}  # fmt: skip


def vessel_model(kind: str, scenario: Scenario) -> VesselModel:
    """The vessel of `kind` for `scenario`: Table 1 per strut, the layout and the named points by the rules of
    `wavecat.vessels.Layout.of_pontoons` and `craft_points` (the paper's 2.4 m pontoons, or the craft's own)."""
    if kind not in KINDS:
        raise ValueError(f"kind = {kind!r} is invalid: must be one of {', '.join(KINDS)}")
    craft = get_craft(scenario.name)
    length, layout = (MODEL_LENGTH, Layout()) if craft is None else (craft.length, Layout.of_pontoons(
        craft.length, craft.radius))  # fmt: skip
    return VesselModel(kind, scenario.vessel, layout, craft_points(length))


def _end_components(model: VesselModel, scenario: Scenario, controller_step: float | None, fmu_prefix: str,
                    sea: WaveModel | None, comfort: bool, pontoon: dict, strut: dict, feedback: str = "state",
                    force_at: str = "pontoon") -> list[tuple]:  # fmt: skip
    """The half or whole vessel: a wave and a pontoon per end (``wave_<end>``, ``pontoon_<end>``), the vessel,
    the MIMO controller (with output feedback, one CraftSensors per end, ``sensors_<end>``, each its own noise
    seed). Every end's wave has the seed of the system (one sea): under eq (3) the end meets the
    leading end's record its distance aft over v later (`delay`), in a spectral sea at its position (`x`, `y`,
    full scale)."""
    v, w, kind = scenario.vessel, scenario.wave, model.kind
    layout = {n: getattr(model.layout, n) for n in LAYOUT_FIELDS[kind]}
    bow, seat = (p for p in model.points if p.name != "centre")
    points = {"bow_x": bow.x, "seat_x": seat.x, **({"seat_y": seat.y} if kind == "whole" else {})}
    base = {**_wave_parameters(scenario, sea), "seed": WAVE_SEED}
    delays = eq3_delays(model, w)
    comps = []
    for i, end in enumerate(model.ends):
        if sea is None:
            at = {"delay": float(delays[i])}
        else:
            at = {"x": end.x * sea.scale, "y": end.y * sea.scale}
        comps.append((f"wave_{end.name}", _source(fmu_prefix, "wave"), BASE_STEP, {**base, **at}))
    for end in model.ends:
        comps.append((f"pontoon_{end.name}", _source(fmu_prefix, "pontoon"), BASE_STEP, dict(pontoon)))
    body = {"ms": v.ms, "mu": v.mu, "ks": v.ks, "bs": v.bs, **strut, **layout, **points, "heave_start": 0.0}
    comps.append(("vessel", _source(fmu_prefix, f"{kind}_vessel"), BASE_STEP, body))
    if controller_step is not None:
        design = {**_design(scenario), **layout, **_control(scenario, controller_step, sea, feedback, force_at)}
        if feedback == "output":  # the quarter's sensors at every end, each with its own noise
            for i, end in enumerate(model.ends):
                comps.append((f"sensors_{end.name}", _source(fmu_prefix, "sensors"), controller_step,
                              {"sample_period": controller_step, "noise_seed": SENSOR_SEED + i}))  # fmt: skip
        comps.append(("controller", _source(fmu_prefix, f"{kind}_controller"), controller_step, design))
    if comfort:
        scale = getattr(sea, "scale", DEFAULT_SCALE if get_craft(scenario.name) is None else 1.0)
        comps.append(("comfort", _source(fmu_prefix, "comfort"), BASE_STEP, {"scale": scale}))
    return comps


def _end_connections(model: VesselModel, controlled: bool, comfort: bool, feedback: str = "state",
                     force_at: str = "pontoon") -> list[tuple[str, str, str, str]]:  # fmt: skip
    """The quarter loop's connections once per end (``<signal>_<end>`` on the vessel and the controller)."""
    cons = []
    for end in (e.name for e in model.ends):
        wave, pontoon = f"wave_{end}", f"pontoon_{end}"
        cons += [
            (wave, "w", pontoon, "w"),
            ("vessel", f"zu_{end}", pontoon, "zu"),
            (pontoon, "F", "vessel", f"F_{end}"),
            (pontoon, "stiffness", "vessel", f"stiffness_{end}"),
            ("vessel", f"zu_dot_{end}", pontoon, "zu_dot"),
            (wave, "w_dot", pontoon, "w_dot"),
            (wave, "w_ddot", pontoon, "w_ddot"),
            (pontoon, "added_mass", "vessel", f"added_mass_{end}"),
        ]
    if controlled and feedback == "output":  # every end's sensors read the vessel above it and its pontoon's gap
        for end in (e.name for e in model.ends):
            sensors = f"sensors_{end}"
            cons += [("vessel", f"acc_{end}", sensors, "acc_true"), ("vessel", f"travel_{end}", sensors, "travel_true"),
                     ("vessel", f"zu_{end}", sensors, "zu"), (f"wave_{end}", "w", sensors, "w")]  # fmt: skip
            cons += [(sensors, s, "controller", f"{s}_{end}") for s in ("acc", "travel", "deflection")]
    elif controlled:
        cons += [("vessel", s, "controller", s) for s in model.states]
    for end in (e.name for e in model.ends) if controlled else ():
        if feedback == "state":
            cons.append((f"wave_{end}", "w", "controller", f"w_{end}"))
        target = ("vessel", f"U_strut_{end}") if force_at == "strut" else (f"pontoon_{end}", "U_cmd")
        cons.append(("controller", f"U_cmd_{end}", *target))
    if comfort:
        cons.append(("vessel", "acc_seat", "comfort", "acc"))
    return cons


def start_values(
    scenario: Scenario,
    *,
    controlled: bool,
    seed: int = WAVE_SEED,
    sea: WaveModel | None = None,
    kind: str = "quarter",
    feedback: str = "state",
    force_at: str = "pontoon",
) -> dict[str, dict[str, Any]]:
    """{component: {variable: value}} of `scenario` for the shipped systems, the wave FMU seeded with `seed`.

    The one map from the physics' parameters to the FMUs' start values: the same values that
    `components` writes into the .ssd files, for a scenario (and a sea) given at run time. No
    controller when not `controlled`; a comfort meter's values in any case (a caller drops the
    components its system does not have).
    """
    comps = components(scenario, CONTROLLER_STEP if controlled else None, sea=sea, comfort=True, kind=kind,
                       feedback=feedback if controlled else "state",
                       force_at=force_at if controlled else "pontoon")  # fmt: skip
    values = {c: dict(p) for c, _, _, p in comps}
    for name in (c for c in values if c == "wave" or c.startswith("wave_")):
        values[name]["seed"] = int(seed)
        values[name].setdefault("wave_model", "eq3")  # explicit: a system file may choose another sea
        values[name].setdefault("wave_model_number", WAVE_MODEL_NUMBERS[values[name]["wave_model"]])
    return values


def connections(
    controlled: bool, comfort: bool = False, kind: str = "quarter", feedback: str = "state", force_at: str = "pontoon"
) -> list[tuple[str, str, str, str]]:
    """(start, output, end, input) of the system. With output feedback the controller reads the cabin's
    accelerometer, the strut's travel and the pontoon's deflection (its pressure) from the sensors, which read the
    vessel and the pontoon's compression zu - w; nothing connects the wave to the controller. With the force in
    the strut the controller's U_cmd drives the vessel's U_strut, not the pontoon's U_cmd."""
    if kind != "quarter":
        return _end_connections(VesselModel(kind), controlled, comfort, feedback, force_at)
    cons = [
        ("wave", "w", "pontoon", "w"),
        ("vessel", "zu", "pontoon", "zu"),
        ("pontoon", "F", "vessel", "F"),
        ("pontoon", "stiffness", "vessel", "stiffness"),  # implicit contact (docs/coupling.md)
        # the floating pontoon (pontoon.mode = floating): the velocities of its radiation and water entry, and the
        # water's added mass, which the vessel integrates implicitly; unused (0) in the linear and gas modes
        ("vessel", "zu_dot", "pontoon", "zu_dot"),
        ("wave", "w_dot", "pontoon", "w_dot"),
        ("wave", "w_ddot", "pontoon", "w_ddot"),  # its diffraction force
        ("pontoon", "added_mass", "vessel", "added_mass"),
    ]
    if controlled and feedback == "output":
        cons += [("vessel", "zs_ddot", "sensors", "acc_true"), ("vessel", "travel", "sensors", "travel_true"),
                 ("vessel", "zu", "sensors", "zu"), ("wave", "w", "sensors", "w")]  # fmt: skip
        cons += [("sensors", s, "controller", s) for s in ("acc", "travel", "deflection")]
    elif controlled:
        cons += [("vessel", s, "controller", s) for s in ("zs_dot", "zu_dot", "zs", "zu")]
        cons.append(("wave", "w", "controller", "w"))
    if controlled:
        cons.append(("controller", "U_cmd", *(("vessel", "U_strut") if force_at == "strut" else ("pontoon", "U_cmd"))))
    if comfort:
        cons.append(("vessel", "zs_ddot", "comfort", "acc"))
    return cons


class Spec(NamedTuple):
    """How a shipped system is made."""

    controller_step: float | None  #: None: passive (no controller)
    comfort: bool = False  #: a ComfortMeter on the cabin acceleration
    sea: str = "eq3"  #: the wave model: eq3 (the scenario's) or a sea state code "ss4"
    kind: str = "quarter"  #: the vessel of section 2.1 (`wavecat.vessels.KINDS`)
    feedback: str = "state"  #: the controller's: the state, or the craft's sensors (`FEEDBACK`)
    force_at: str = "pontoon"  #: where the controller's force acts (`wavecat.plant.FORCE_AT`)

    @property
    def controlled(self) -> bool:
        return self.controller_step is not None


SPECS = {
    "passive": Spec(None),
    "semi_active": Spec(CONTROLLER_STEP),
    "semi_active_single_rate": Spec(BASE_STEP),
    "semi_active_output": Spec(CONTROLLER_STEP, feedback="output"),
    "semi_active_strut": Spec(CONTROLLER_STEP, force_at="strut"),
    "semi_active_strut_output": Spec(CONTROLLER_STEP, feedback="output", force_at="strut"),
    "passive_comfort": Spec(None, comfort=True, sea="ss4"),
    "semi_active_comfort": Spec(CONTROLLER_STEP, comfort=True, sea="ss4"),
    "semi_active_output_comfort": Spec(CONTROLLER_STEP, comfort=True, sea="ss4", feedback="output"),
    "semi_active_strut_comfort": Spec(CONTROLLER_STEP, comfort=True, sea="ss4", force_at="strut"),
    "semi_active_strut_output_comfort": Spec(
        CONTROLLER_STEP, comfort=True, sea="ss4", feedback="output", force_at="strut"
    ),  # fmt: skip
    "half_passive": Spec(None, kind="half"),
    "half_semi_active": Spec(CONTROLLER_STEP, kind="half"),
    "whole_passive": Spec(None, kind="whole"),
    "whole_semi_active": Spec(CONTROLLER_STEP, kind="whole"),
    "half_passive_comfort": Spec(None, comfort=True, sea="ss4", kind="half"),
    "half_semi_active_comfort": Spec(CONTROLLER_STEP, comfort=True, sea="ss4", kind="half"),
    "whole_passive_comfort": Spec(None, comfort=True, sea="ss4", kind="whole"),
    "whole_semi_active_comfort": Spec(CONTROLLER_STEP, comfort=True, sea="ss4", kind="whole"),
}
"""System name -> how it is made. The comfort systems meet sea state 4 head on at 30 kn (full scale); the whole
vessel's ComfortMeter sits on the crew seat."""


def _end_controllers() -> dict[str, Spec]:
    """The half and whole vessel with the quarter's other controllers once per end: the LQG on the sensors, the force
    in the struts, both (each also with a ComfortMeter)."""
    return {system_name(kind, feedback=fb, force_at=fa, comfort=c): Spec(CONTROLLER_STEP, comfort=c, sea="ss4" if c
                                                                         else "eq3", kind=kind, feedback=fb,
                                                                         force_at=fa)
            for kind in ("half", "whole") for fb, fa in (("output", "pontoon"), ("state", "strut"), ("output", "strut"))
            for c in (False, True)}  # fmt: skip


SPECS.update(_end_controllers())


def with_controller(name: str, controller: Path, folder: Path, preset: str = DEFAULT_PRESET) -> list[Path]:
    """Write the shipped system `name` with a user's controller FMU in place of wavecat's, and its passive partner,
    into `folder` (absolute sources: this installation's FMUs, and `controller`). Returns the two files.

    The controller keeps its own start values; its connections are the shipped system's (with output feedback, the
    sensors' ``acc``, ``travel``, ``deflection`` in, ``U_cmd`` out to the pontoon's U_cmd or the vessel's U_strut;
    on the half and whole vessel each with ``_<end>``, one per end), so the FMU must have those variables (the
    reader says which it lacks). ``wavecat compare --systems FOLDER`` and
    ``wavecat seastate --systems FOLDER``, with the feedback and force of `name`, then run it (docs/control.md).
    """
    spec = SPECS.get(name)
    if spec is None or not spec.controlled:
        controlled = [n for n, s in SPECS.items() if s.controlled]
        raise InvalidValue("system", name, f"a controlled system: one of {', '.join(controlled)}")
    controller = Path(controller).resolve()
    if controller.suffix != ".fmu" or not controller.is_file():
        raise InvalidValue("controller", str(controller), "an .fmu file")
    sc, prefix = PRESETS[preset], str(fmu_dir())
    folder.mkdir(parents=True, exist_ok=True)
    partner = system_name(spec.kind, False, comfort=spec.comfort)
    written = []
    for n, s in ((partner, SPECS[partner]), (name, spec)):
        comps = components(sc, s.controller_step, prefix, sea=_sea(s), comfort=s.comfort, kind=s.kind,
                           feedback=s.feedback, force_at=s.force_at)  # fmt: skip
        comps = [(c, str(controller), step, {}) if c == "controller" else (c, src, step, p)
                 for c, src, step, p in comps]  # fmt: skip
        written.append(write_ssd(folder / f"{n}.ssd", n, comps,
                                 connections(s.controlled, s.comfort, s.kind, s.feedback, s.force_at), BASE_STEP,
                                 STOP_TIME))  # fmt: skip
    return written


def _sea(spec: Spec) -> WaveModel | None:
    return None if spec.sea == "eq3" else SpectralSea.from_sea_state(int(spec.sea.removeprefix("ss")))


def write_systems(
    directory: Path = SYSTEMS_DIR, preset: str = DEFAULT_PRESET, fmu_prefix: str = FMU_PREFIX
) -> list[Path]:
    """Write the shipped systems for `preset` into `directory` (FMU sources under fmu_prefix)."""
    sc = PRESETS[preset]
    directory.mkdir(parents=True, exist_ok=True)
    return [
        write_ssd(
            directory / f"{name}.ssd",
            name,
            components(
                sc,
                spec.controller_step,
                fmu_prefix,
                sea=_sea(spec),
                comfort=spec.comfort,
                kind=spec.kind,
                feedback=spec.feedback,
                force_at=spec.force_at,
            ),  # fmt: skip
            connections(spec.controlled, spec.comfort, spec.kind, spec.feedback, spec.force_at),
            BASE_STEP,
            STOP_TIME,
        )  # fmt: skip
        for name, spec in SPECS.items()
    ]


if __name__ == "__main__":
    for p in write_systems():
        print(f"wrote {p}")
