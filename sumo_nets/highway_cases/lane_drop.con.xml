<?xml version="1.0" encoding="UTF-8"?>
<!-- up lane 0 has no successor: it ends at "drop". -->
<connections>
    <connection from="up" to="down" fromLane="1" toLane="0"/>
    <connection from="up" to="down" fromLane="2" toLane="1"/>
</connections>
