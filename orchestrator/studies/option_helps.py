"""The help texts of the run options that take a paragraph (`wavecat.orchestrator.studies.options.OPTIONS`)."""

__all__ = ["CONSTRAINTS", "FEEDBACK", "FORCE_AT", "OBJECTIVE", "STRUT_ACTUATOR"]

FEEDBACK = (
    "what the controller feeds back: state (the paper's: the whole state, the wave included) or output (the "
    "craft's sensors through a Kalman filter; the half and whole vessel: the sensors at every end: docs/control.md)"
)
FORCE_AT = (
    "where the controller's force acts: pontoon (the paper's, in the pontoon's air) or strut (an actuator in "
    "the suspension strut; the half and whole vessel: one per end)"
)
STRUT_ACTUATOR = (
    "with --force-at strut: active, any force; dissipative, a controllable damper that only takes "
    "energy out (docs/control.md)"
)
OBJECTIVE = (
    "what the GA minimises: eq19 (the sum of the three RMS ratios, the paper), wrms (ISO 2631-1 Wk-weighted RMS "
    "cabin acceleration ratio) or msdv (motion sickness dose value ratio); with --fitness analytic the comfort "
    "ratios need --sea-state"
)
CONSTRAINTS = (
    "what a candidate must meet: eq21 (every RMS ratio below the passive's, the paper) or craft (the full-scale "
    "craft's force budget, RMS U <= force_budget W, and its stroke, on the end stops at most 1 %% of the time: "
    "docs/control.md)"
)
