"""The weights of `wavecat actuators`' controllers tuned for the craft: written by `make tune`
(`actuator_tuning.write_tuned`); do not edit by hand."""

__all__ = ["TUNED"]

TUNED = {
    "wamv-12m": {
        "cases": {
            "output-pontoon-active": {
                "e": (77.03407474911783, 130587.82085893092, 296720.89319895266),
                "evaluations": 106,
                "feasible": False,
                "fitness": 40.91240143524892,
            },
            "output-strut-active": {
                "e": (649743.2943692683, 4.2221054437814605, 129.69355996509998),
                "evaluations": 106,
                "feasible": True,
                "fitness": 0.5437852284372746,
            },
            "output-strut-dissipative": {
                "e": (302398.33129868686, 33637.8657515527, 0.010517390554024232),
                "evaluations": 106,
                "feasible": True,
                "fitness": 0.5500761284795186,
            },
            "state-pontoon-active": {
                "e": (598321.706478463, 2.4701222740650453, 24690.811516330818),
                "evaluations": 106,
                "feasible": False,
                "fitness": 39.968223876505114,
            },
            "state-strut-active": {
                "e": (161317.2469081221, 4.10136550814729, 0.025430875415766392),
                "evaluations": 106,
                "feasible": True,
                "fitness": 0.5254592894651786,
            },
            "state-strut-dissipative": {
                "e": (357138.15121424675, 14611.229952060916, 229.81251251936067),
                "evaluations": 106,
                "feasible": True,
                "fitness": 0.5172544680830228,
            },
        },
        "tuning": {
            "constraints": "craft",
            "force_limit": 0.3333333333333333,
            "ga_seed": 0,
            "generations": 6,
            "heading": 180.0,
            "objective": "wrms",
            "population": 16,
            "space": "log10",
            "speed_kn": 30.0,
            "state": 4,
            "stop_time": 55.0,
            "transient": 5.0,
            "water": "floating",
        },
        "wave_seed": 2,
    }
}
