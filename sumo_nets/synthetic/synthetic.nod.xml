<?xml version="1.0" encoding="UTF-8"?>
<!-- Synthetic highway: 3-lane mainline with an on-ramp merging through a 100 m acceleration lane. -->
<nodes>
    <node id="start" x="0.0"   y="0.0"   type="priority"/>
    <node id="merge" x="150.0" y="0.0"   type="priority"/>
    <node id="drop"  x="250.0" y="0.0"   type="priority"/>
    <node id="end"   x="398.5" y="22.0"  type="priority"/>
    <node id="ramp"  x="40.0"  y="-45.0" type="priority"/>
</nodes>
