<?xml version="1.0" encoding="UTF-8"?>
<!-- cloverleaf: a 2-lane mainline (33 m/s); at "diverge" a loop ramp leaves its right lane and turns
     right through 270 degrees on a 55 m radius (its limit, unrealistically, 33 m/s too: the drivers
     must slow for the curve themselves), then runs 40 m north and ends. -->
<nodes>
    <node id="start" x="0.00" y="0.00" type="priority"/>
    <node id="diverge" x="700.00" y="0.00" type="priority"/>
    <node id="end" x="1000.00" y="0.00" type="priority"/>
    <node id="loop_end" x="645.00" y="-60.40" type="priority"/>
    <node id="cross_end" x="645.00" y="-20.40" type="priority"/>
</nodes>
