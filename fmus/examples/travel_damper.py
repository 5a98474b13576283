"""A user's own controller FMU, as a designer would write one: a damper on the strut's measured travel rate.

It reads what the craft's sensors give (CraftSensors: ``acc``, ``travel``, ``deflection``; only ``travel`` is
used) and commands a force in the strut, ``U_cmd = -c d(travel)/dt``, the rate a backward difference over its
communication step, clipped at ``limit``. It is plain pythonfmu, with nothing of wavecat inside: build it with
``pythonfmu build -f fmus/examples/travel_damper.py`` and put it in a shipped loop
(`wavecat.orchestrator.studies.shipped_systems.with_controller`, docs/control.md "Your own controller").
"""

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class TravelDamper(Fmi2Slave):
    author = "wavecat example"
    description = "Extra strut damping from the measured travel rate: U_cmd = -c d(travel)/dt, clipped at limit"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.c = 300.0
        self.limit = 1000.0
        self.acc = 0.0
        self.travel = 0.0
        self.deflection = 0.0
        self.U_cmd = 0.0
        self._last = None  # the travel read at the last sample
        self.register_variable(
            Real(
                "c",
                causality=Fmi2Causality.parameter,
                variability=Fmi2Variability.tunable,
                description="damping coefficient [N s/m]",
            )
        )
        self.register_variable(
            Real(
                "limit",
                causality=Fmi2Causality.parameter,
                variability=Fmi2Variability.tunable,
                description="force limit [N]",
            )
        )
        for name in ("acc", "travel", "deflection"):
            self.register_variable(Real(name, causality=Fmi2Causality.input, description=f"sensor reading {name}"))
        self.register_variable(
            Real(
                "U_cmd",
                causality=Fmi2Causality.output,
                description="force in the strut [N], from the samples up to the last step's start",
            )
        )

    def do_step(self, current_time, step_size):
        # the rate between the last two samples (a backward difference), the force held until the next step: a
        # plain do_step controller, one sample behind its inputs
        rate = 0.0 if self._last is None else (self.travel - self._last) / step_size
        self.U_cmd = max(-self.limit, min(self.limit, -self.c * rate))
        self._last = self.travel
        return True
