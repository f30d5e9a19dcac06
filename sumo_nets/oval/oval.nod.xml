<?xml version="1.0" encoding="UTF-8"?>
<!-- oval: the racetrack of the driving-styles experiment (issue 16): two 400 m straights and two
     half circles of 300 m radius (the middle lane's centre), three 3.6 m lanes, driven
     counter-clockwise; 2,685 m a lap on the middle lane. -->
<nodes>
    <node id="south_west" x="0.00" y="0.00" type="priority"/>
    <node id="south_east" x="400.00" y="0.00" type="priority"/>
    <node id="north_east" x="400.00" y="600.00" type="priority"/>
    <node id="north_west" x="0.00" y="600.00" type="priority"/>
</nodes>
