"""A user's own controller FMU for the whole vessel: a damper on every strut's measured travel rate.

The whole vessel's form of travel_damper.py: it reads what the craft's sensors at every pontoon end give (one
CraftSensors per end: ``acc_<end>``, ``travel_<end>``, ``deflection_<end>``; only the travels are used) and commands
a force in every strut, ``U_cmd_<end> = -c d(travel_<end>)/dt``, each rate a backward difference over its
communication step, clipped at ``limit``. Plain pythonfmu, nothing of wavecat inside: build it with
``pythonfmu build -f fmus/examples/travel_dampers.py`` and put it in a shipped whole-vessel loop
(`wavecat.orchestrator.studies.shipped_systems.with_controller`, docs/control.md "Your own controller").
"""

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real

ENDS = ("fore_port", "fore_starboard", "aft_port", "aft_starboard")


class TravelDampers(Fmi2Slave):
    author = "wavecat example"
    description = "Extra damping in every strut from its measured travel rate: U_cmd = -c d(travel)/dt, clipped"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.c = 300.0
        self.limit = 1000.0
        self._last = None  # the travels read at the last sample
        for name, text in (("c", "damping coefficient [N s/m]"), ("limit", "force limit [N]")):
            self.register_variable(Real(name, causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.tunable, description=text))  # fmt: skip
        for end in ENDS:
            for kind in ("acc", "travel", "deflection"):
                setattr(self, f"{kind}_{end}", 0.0)
                self.register_variable(Real(f"{kind}_{end}", causality=Fmi2Causality.input,
                                            description=f"sensor reading {kind} at the {end} end"))  # fmt: skip
            setattr(self, f"U_cmd_{end}", 0.0)
            self.register_variable(Real(f"U_cmd_{end}", causality=Fmi2Causality.output,
                                        description=f"force in the {end} strut [N], from the samples up to the "
                                        "last step's start"))  # fmt: skip

    def do_step(self, current_time, step_size):
        travels = [getattr(self, f"travel_{end}") for end in ENDS]
        for i, end in enumerate(ENDS):
            rate = 0.0 if self._last is None else (travels[i] - self._last[i]) / step_size
            setattr(self, f"U_cmd_{end}", max(-self.limit, min(self.limit, -self.c * rate)))
        self._last = travels
        return True
