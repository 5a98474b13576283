within WaveCat;
model QuarterVessel "Quarter vessel, eq (2): cabin (sprung) mass on the suspension, pontoon (unsprung) mass"
  parameter Modelica.Units.SI.Mass ms = 13.5 "mass of the quarter payload (cabin)";
  parameter Modelica.Units.SI.Mass mu = 36.0 "mass of half a pontoon";
  parameter Modelica.Units.SI.TranslationalSpringConstant ks = 4500.0 "suspension spring stiffness";
  parameter Modelica.Units.SI.TranslationalDampingConstant bs = 294.0 "suspension damping coefficient";
  parameter Modelica.Units.SI.Position zs_start = 0.0 "initial cabin displacement";
  parameter Modelica.Units.SI.Position zu_start = 0.0 "initial pontoon mass displacement";
  input Modelica.Units.SI.Force F "force of the pontoon on the pontoon mass";
  output Modelica.Units.SI.Position zs(start = zs_start, fixed = true) "cabin displacement";
  output Modelica.Units.SI.Position zu(start = zu_start, fixed = true) "pontoon mass displacement";
  output Modelica.Units.SI.Velocity zs_dot(start = 0.0, fixed = true) "cabin velocity";
  output Modelica.Units.SI.Velocity zu_dot(start = 0.0, fixed = true) "pontoon mass velocity";
  output Modelica.Units.SI.Acceleration zs_ddot "cabin acceleration";
  output Modelica.Units.SI.Position travel "suspension travel zs - zu";
equation
  der(zs) = zs_dot;
  der(zu) = zu_dot;
  ms * der(zs_dot) = -ks * (zs - zu) - bs * (zs_dot - zu_dot);
  mu * der(zu_dot) = ks * (zs - zu) + bs * (zs_dot - zu_dot) + F;
  zs_ddot = der(zs_dot);
  travel = zs - zu;
end QuarterVessel;
