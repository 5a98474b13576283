within WaveCat.Examples;
model GasSine "Passive suspension, gas-spring pontoon, cabin released from 10 mm, omega = sin(2 pi 0.5 t)"
  ClosedLoop sys(controlled = false, gas = true, vessel(zs_start = 0.01),
    omega = sin(2 * Modelica.Constants.pi * 0.5 * time));
end GasSine;
