<?xml version="1.0" encoding="UTF-8"?>
<!-- The mainline edges' lines are their left border (spreadType "right"); the ramp's line is its centre. -->
<edges>
    <edge id="up" from="start" to="merge" numLanes="2" speed="27.0" width="3.6"/>
    <!-- lane 0 is the acceleration lane, fed by the ramp -->
    <edge id="accel" from="merge" to="drop" numLanes="3" speed="27.0" width="3.6"/>
    <edge id="down" from="drop" to="end" numLanes="2" speed="27.0" width="3.6"/>
    <!-- a 300 m radius arc of 30 degrees around (300, -309), ending parallel to the mainline
         where the acceleration lane's centre is (y = -9) -->
    <edge id="ramp" from="ramp_start" to="merge" numLanes="1" speed="22.0" width="3.6" spreadType="center"
          shape="150.00,-49.19 156.85,-45.35 163.80,-41.70 170.85,-38.22 177.98,-34.94 185.19,-31.84 192.49,-28.93 199.86,-26.21 207.29,-23.68 214.80,-21.35 222.35,-19.22 229.97,-17.29 237.63,-15.56 245.33,-14.02 253.07,-12.69 260.84,-11.57 268.64,-10.64 276.46,-9.92 284.30,-9.41 292.15,-9.10 300.00,-9.00"/>
</edges>
