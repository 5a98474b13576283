"""WholeVesselLqr FMU: the MIMO LQR of the whole vessel, one force per end (wavecat.vessel_analysis)."""

from pythonfmu import DefaultExperiment

if __package__:  # imported as wavecat.fmus.<module> (a package: an installed wavecat, the tests)
    from .wavecat_fmu_vessel_lqr import VesselLqrSlave, lqr_variables
else:  # inside an FMU, where the slave scripts are top-level modules side by side
    from wavecat_fmu_vessel_lqr import VesselLqrSlave, lqr_variables


class WholeVesselLqr(VesselLqrSlave):
    """Sampled-data full-state feedback U_cmd = -K [x, w] over the whole vessel's state and its ends' elevations."""

    KIND = "whole"
    description = (
        "MIMO LQR of the whole vessel (eqs 14-18 generalised: every strut's travel, every pontoon's displacement, "
        "the acceleration above every strut; R on every force)"
    )
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=10.0, step_size=0.01)
    VARIABLES = lqr_variables("whole")
