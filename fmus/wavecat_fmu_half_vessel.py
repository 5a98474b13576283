"""HalfVesselPlant FMU: the half vessel of section 2.1 under its pontoons' forces (wavecat.vessel_body)."""

from pythonfmu import DefaultExperiment

if __package__:  # imported as wavecat.fmus.<module> (a package: an installed wavecat, the tests)
    from .wavecat_fmu_bodies import VesselBodySlave, plant_variables
else:  # inside an FMU, where the slave scripts are top-level modules side by side
    from wavecat_fmu_bodies import VesselBodySlave, plant_variables


class HalfVesselPlant(VesselBodySlave):
    """The cabin in heave and pitch on the fore and aft struts of one hull, over the pontoon masses; exact ZOH steps."""

    KIND = "half"
    description = (
        "Half-vessel 4-DOF model (section 2.1): "
        "the cabin in heave and pitch on the fore and aft struts of one hull, driven by the pontoon forces"
    )
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=3.0, step_size=0.001)
    VARIABLES = plant_variables("half")
