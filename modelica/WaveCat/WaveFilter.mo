within WaveCat;
model WaveFilter "Eq (3): w' = -2 pi f0 w + 2 pi sqrt(G0 v) omega, driven by a given omega (white noise in the FMU)"
  parameter Modelica.Units.SI.Frequency f0 = 0.17 "wave cut-off frequency";
  parameter Real G0(unit = "m") = 1e-6 "road-roughness-type wave coefficient";
  parameter Modelica.Units.SI.Velocity v = 15.43 "vessel speed";
  parameter Modelica.Units.SI.Position w_start = 0.0 "initial elevation";
  input Real omega(unit = "1/s") "driving noise";
  output Modelica.Units.SI.Position w(start = w_start, fixed = true) "wave elevation";
equation
  der(w) = -2 * Modelica.Constants.pi * f0 * w + 2 * Modelica.Constants.pi * sqrt(G0 * v) * omega;
end WaveFilter;
