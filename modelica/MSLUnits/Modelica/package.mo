within;
package Modelica "Stand-in for the SI types of the Modelica Standard Library (Modelica.Units.SI) that WaveCat uses"
  package Constants
    constant Real pi = 2 * asin(1.0) "3.14159...";
  end Constants;
  package Units
    package SI
      type Mass = Real(final quantity = "Mass", final unit = "kg", min = 0);
      type Length = Real(final quantity = "Length", final unit = "m");
      type Position = Length;
      type Distance = Length(min = 0);
      type Radius = Length(min = 0);
      type Velocity = Real(final quantity = "Velocity", final unit = "m/s");
      type Acceleration = Real(final quantity = "Acceleration", final unit = "m/s2");
      type Force = Real(final quantity = "Force", final unit = "N");
      type TranslationalSpringConstant = Real(final quantity = "TranslationalSpringConstant", final unit = "N/m");
      type TranslationalDampingConstant = Real(final quantity = "TranslationalDampingConstant", final unit = "N.s/m");
      type Pressure = Real(final quantity = "Pressure", final unit = "Pa", displayUnit = "bar");
      type AbsolutePressure = Pressure(min = 0);
      type Area = Real(final quantity = "Area", final unit = "m2");
      type Volume = Real(final quantity = "Volume", final unit = "m3");
      type Frequency = Real(final quantity = "Frequency", final unit = "Hz");
      type Angle = Real(final quantity = "Angle", final unit = "rad");
    end SI;
  end Units;
  annotation(Documentation(info = "Only for tools without the MSL (rumoca 0.10.2, which CI uses). A Modelica tool
with the MSL loads the real library and never sees this folder. The declarations follow MSL 4.0."));
end Modelica;
