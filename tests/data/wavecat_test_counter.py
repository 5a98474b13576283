"""Test-only FMU: an Integer output (for the type-mismatch check) and a Real that turns NaN at t >= 0.5 s."""

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real


class CounterSlave(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.n = 0
        self.y = 0.0
        self.register_variable(Integer("n", causality=Fmi2Causality.output, variability=Fmi2Variability.discrete))
        self.register_variable(Real("y", causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        self.n += 1
        self.y = float("nan") if current_time + step_size >= 0.5 else current_time
        return True
