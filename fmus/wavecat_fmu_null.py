"""NullSlave: a do-nothing pythonfmu FMU (one input, one output): the baseline of `make bench`."""

from pythonfmu import Fmi2Causality, Fmi2Slave, Real


class NullSlave(Fmi2Slave):
    description = "Benchmark baseline: copies its input to its output, nothing else"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.u = 0.0
        self.y = 0.0
        self.register_variable(Real("u", causality=Fmi2Causality.input))
        self.register_variable(Real("y", causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        self.y = self.u
        return True
