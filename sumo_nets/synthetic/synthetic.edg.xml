<?xml version="1.0" encoding="UTF-8"?>
<edges>
    <!-- mainline upstream: 3 lanes, straight -->
    <edge id="up"    from="start" to="merge" numLanes="3" speed="27.0" width="3.6"/>
    <!-- merge section: 4 lanes, lane 0 is the acceleration lane fed by the ramp -->
    <edge id="accel" from="merge" to="drop"  numLanes="4" speed="27.0" width="3.6"/>
    <!-- downstream: 3 lanes on a gentle left-hand curve (radius about 500 m) -->
    <edge id="down"  from="drop"  to="end"   numLanes="3" speed="27.0" width="3.6"
          shape="250.0,0.0 275.0,0.62 300.0,2.5 325.0,5.62 350.0,9.98 375.0,15.56 398.5,22.0"/>
    <!-- on-ramp: one lane -->
    <edge id="ramp"  from="ramp"  to="merge" numLanes="1" speed="20.0" width="3.6"
          shape="40.0,-45.0 90.0,-20.0 150.0,-10.8"/>
</edges>
