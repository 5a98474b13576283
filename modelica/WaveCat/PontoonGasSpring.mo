within WaveCat;
model PontoonGasSpring "Pontoon force on the pontoon mass: linear spring, or the gas spring of eqs (5)-(13)"
  parameter Boolean gas = false "true: the gas spring of section 3; false: the linear spring kp";
  parameter Modelica.Units.SI.TranslationalSpringConstant kp = 16000.0 "linear mode: pontoon stiffness";
  parameter Modelica.Units.SI.Radius R = 0.25 "radius of the undeformed cross-section";
  parameter Modelica.Units.SI.Length a = 0.12 "chord of the rigid sky (saddle)";
  parameter Modelica.Units.SI.Length L = 1.2 "length of the cylindrical section";
  parameter Modelica.Units.SI.Pressure p0 = 24860.0 "initial internal gauge pressure";
  parameter Modelica.Units.SI.AbsolutePressure pa = 101325.0 "ambient pressure";
  parameter Modelica.Units.SI.Force static_load = 485.429175 "weight carried, (ms + mu) g";
  parameter Modelica.Units.SI.Position x_static = 0.04751359776471284
    "static compression where the gas force equals static_load (wavecat.gasspring.GasSpring.equilibrium)";
  final parameter Modelica.Units.SI.Angle alpha = 2 * asin(a / (2 * R)) "central angle of the saddle";
  final parameter Modelica.Units.SI.Volume V0 = Modelica.Constants.pi * R ^ 2 * L "volume at x = 0";
  input Modelica.Units.SI.Position w "wave elevation";
  input Modelica.Units.SI.Position zu "pontoon mass displacement";
  input Modelica.Units.SI.Force U_cmd "semi-active force (ideal actuator)";
  output Modelica.Units.SI.Force F "force on the pontoon mass";
  Modelica.Units.SI.Position x "compression, x_static - (zu - w)";
  Modelica.Units.SI.Length b(start = 0.3) "flat contact length: the root of the closure condition (7')";
  Modelica.Units.SI.Angle theta "angle of each side arc, eq (5) with beta = b / R";
  Modelica.Units.SI.Length h "saddle chord to flat, eq (6)";
  Modelica.Units.SI.Area S "cross-section area, eq (9)";
  Modelica.Units.SI.Pressure p "internal gauge pressure, eq (11)";
  Modelica.Units.SI.Force F_gas "gas force on the saddle, eq (12) less p0 S0";
equation
  x = x_static - (zu - w);
  h = R * (1 + cos(alpha / 2)) - x;
  theta = Modelica.Constants.pi - alpha / 2 - b / (2 * R);
  (a / 2 - b / 2) ^ 2 + h ^ 2 = 2 * R ^ 2 * (1 + cos(alpha / 2 + b / (2 * R)));
  S = R ^ 2 * (alpha - sin(alpha)) / 2 + R ^ 2 * (theta - sin(theta)) + (a + b) * h / 2;
  p = (p0 + pa) * V0 / (S * L) - pa;
  F_gas = (p - p0) * a * L;
  F = if gas then F_gas - static_load + U_cmd else -kp * (zu - w) + U_cmd;
end PontoonGasSpring;
