within WaveCat;
model LqrController "Eq (16): U = -K x, x = [zs', zu', zs, zu, w], K designed offline (wavecat.lqr.lqr_design)"
  parameter Real K[5] = {0, 0, 0, 0, 0} "state feedback gain [N s/m, N s/m, N/m, N/m, N/m]";
  input Modelica.Units.SI.Velocity zs_dot "cabin velocity";
  input Modelica.Units.SI.Velocity zu_dot "pontoon mass velocity";
  input Modelica.Units.SI.Position zs "cabin displacement";
  input Modelica.Units.SI.Position zu "pontoon mass displacement";
  input Modelica.Units.SI.Position w "wave elevation";
  output Modelica.Units.SI.Force U_cmd "semi-active force demand";
equation
  U_cmd = -(K[1] * zs_dot + K[2] * zu_dot + K[3] * zs + K[4] * zu + K[5] * w);
end LqrController;
