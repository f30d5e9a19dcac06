<?xml version="1.0" encoding="UTF-8"?>
<!-- accel lane 0 (the acceleration lane) has no successor: it ends at "drop". -->
<connections>
    <connection from="up" to="accel" fromLane="0" toLane="1"/>
    <connection from="up" to="accel" fromLane="1" toLane="2"/>
    <connection from="ramp" to="accel" fromLane="0" toLane="0"/>
    <connection from="accel" to="down" fromLane="1" toLane="0"/>
    <connection from="accel" to="down" fromLane="2" toLane="1"/>
</connections>
