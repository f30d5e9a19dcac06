<?xml version="1.0" encoding="UTF-8"?>
<!-- lane_drop: a 3-lane mainline (30 m/s) whose rightmost lane ends at "drop"; 2 lanes go on. -->
<nodes>
    <node id="start" x="0.00" y="0.00" type="priority"/>
    <node id="drop" x="600.00" y="0.00" type="priority"/>
    <node id="end" x="900.00" y="0.00" type="priority"/>
</nodes>
