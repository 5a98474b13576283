within WaveCat.Examples;
model LqrSine "LQR (paper-as-printed K), linear pontoon, cabin released from 10 mm, omega = sin(2 pi 0.5 t)"
  ClosedLoop sys(controlled = true, K = {-68.4105573582189, 713.049741795955, -4328.719874094277,
    4328.740440244582, 670.7624566344352}, vessel(zs_start = 0.01),
    omega = sin(2 * Modelica.Constants.pi * 0.5 * time));
end LqrSine;
