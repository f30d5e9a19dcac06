<?xml version="1.0" encoding="UTF-8"?>
<edges>
    <edge id="up" from="start" to="taper" numLanes="3" speed="30.0" width="3.6"/>
    <!-- the three through lanes plus the deceleration lane (lane 0), which cars enter by changing lanes -->
    <edge id="decel" from="taper" to="diverge" numLanes="4" speed="30.0" width="3.6"/>
    <edge id="down" from="diverge" to="end" numLanes="3" speed="30.0" width="3.6"/>
    <!-- a 300 m radius arc of 40 degrees to the right around (750, -312.6), tangent to decel's lane 0
         where it ends; its line is the lane centre -->
    <edge id="exit" from="diverge" to="exit_end" numLanes="1" speed="25.0" width="3.6" spreadType="center"
          shape="750.00,-12.60 760.47,-12.78 770.93,-13.33 781.36,-14.24 791.75,-15.52 802.09,-17.16 812.37,-19.16 822.58,-21.51 832.69,-24.22 842.71,-27.28 852.61,-30.69 862.38,-34.44 872.02,-38.54 881.51,-42.96 890.84,-47.72 900.00,-52.79 908.98,-58.19 917.76,-63.89 926.34,-69.89 934.70,-76.20 942.84,-82.79"/>
</edges>
