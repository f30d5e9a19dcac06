<?xml version="1.0" encoding="UTF-8"?>
<connections>
    <connection from="main_in" to="main_out" fromLane="0" toLane="0"/>
    <connection from="main_in" to="main_out" fromLane="1" toLane="1"/>
    <connection from="main_in" to="loop" fromLane="0" toLane="0"/>
    <connection from="loop" to="cross" fromLane="0" toLane="0"/>
</connections>
