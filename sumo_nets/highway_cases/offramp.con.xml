<?xml version="1.0" encoding="UTF-8"?>
<connections>
    <!-- the deceleration lane decel_0 has no predecessor: it opens beside up_0 -->
    <connection from="up" to="decel" fromLane="0" toLane="1"/>
    <connection from="up" to="decel" fromLane="1" toLane="2"/>
    <connection from="up" to="decel" fromLane="2" toLane="3"/>
    <connection from="decel" to="down" fromLane="1" toLane="0"/>
    <connection from="decel" to="down" fromLane="2" toLane="1"/>
    <connection from="decel" to="down" fromLane="3" toLane="2"/>
    <connection from="decel" to="exit" fromLane="0" toLane="0"/>
</connections>
