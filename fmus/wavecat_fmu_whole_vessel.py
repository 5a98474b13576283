"""WholeVesselPlant FMU: the whole vessel of section 2.1 under its pontoons' forces (wavecat.vessel_body)."""

from pythonfmu import DefaultExperiment

if __package__:  # imported as wavecat.fmus.<module> (a package: an installed wavecat, the tests)
    from .wavecat_fmu_bodies import VesselBodySlave, plant_variables
else:  # inside an FMU, where the slave scripts are top-level modules side by side
    from wavecat_fmu_bodies import VesselBodySlave, plant_variables


class WholeVesselPlant(VesselBodySlave):
    """The cabin in heave, pitch and roll on four struts, over the pontoon masses; exact ZOH steps."""

    KIND = "whole"
    description = (
        "Whole-vessel 7-DOF model (section 2.1): "
        "the cabin in heave, pitch and roll on four struts, driven by the pontoon forces"
    )
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=3.0, step_size=0.001)
    VARIABLES = plant_variables("whole")
