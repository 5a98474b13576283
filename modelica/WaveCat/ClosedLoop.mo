within WaveCat;
model ClosedLoop "Wave, pontoon, quarter vessel and (if controlled) the LQR: the semi_active / passive systems"
  parameter Boolean controlled = true "false: passive suspension (U = 0)";
  parameter Boolean gas = false "pontoon as the gas spring of section 3";
  parameter Real K[5] = {0, 0, 0, 0, 0} "LQR gain";
  input Real omega(unit = "1/s") "driving noise of the wave filter";
  WaveFilter wave;
  PontoonGasSpring pontoon(gas = gas);
  QuarterVessel vessel;
  LqrController controller(K = K);
equation
  wave.omega = omega;
  pontoon.w = wave.w;
  pontoon.zu = vessel.zu;
  vessel.F = pontoon.F;
  controller.zs_dot = vessel.zs_dot;
  controller.zu_dot = vessel.zu_dot;
  controller.zs = vessel.zs;
  controller.zu = vessel.zu;
  controller.w = wave.w;
  pontoon.U_cmd = if controlled then controller.U_cmd else 0.0;
end ClosedLoop;
