within;
package WaveCat "Wave-adaptive catamaran with an inflatable gas-spring pontoon and LQR semi-active control (Zhang et al. 2023)"
  annotation(Documentation(info = "The Modelica form of the wavecat FMUs, a second implementation of the paper's
equations: QuarterVessel (eq 2, VesselPlant.fmu), PontoonGasSpring (linear spring or the gas spring of eqs 5-13,
PontoonGasSpring.fmu), LqrController (eq 16 with K as parameters; continuous, where the FMU samples every 10 ms),
WaveFilter (eq 3 driven by a given omega), ClosedLoop, and Examples with bound inputs. Parameters default to
Table 1 and to the wavecat defaults; see docs/modelica.md."));
end WaveCat;
