<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-14 00:54:38 by Eclipse SUMO netconvert Version 1.15.0
<configuration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="merge_end.nod.xml"/>
        <edge-files value="merge_end.edg.xml"/>
        <connection-files value="merge_end.con.xml"/>
    </input>

    <output>
        <output-file value="merge_end.net.xml"/>
    </output>

    <processing>
        <geometry.min-radius.fix value="false"/>
    </processing>

    <junctions>
        <no-turnarounds value="true"/>
    </junctions>

</configuration>
-->

<net version="1.9" junctionCornerDetail="5" limitTurnSpeed="5.50" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="0.00,49.19" convBoundary="0.00,0.00,850.00,49.19" origBoundary="0.00,-49.19,850.00,0.00" projParameter="!"/>

    <edge id=":drop_0" function="internal">
        <lane id=":drop_0_0" index="0" speed="27.00" length="8.00" width="3.60" shape="546.00,43.79 554.00,43.79"/>
        <lane id=":drop_0_1" index="1" speed="27.00" length="8.00" width="3.60" shape="546.00,47.39 554.00,47.39"/>
    </edge>
    <edge id=":merge_0" function="internal">
        <lane id=":merge_0_0" index="0" speed="24.50" length="3.00" width="3.60" shape="298.50,40.17 301.50,40.19"/>
    </edge>
    <edge id=":merge_1" function="internal">
        <lane id=":merge_1_0" index="0" speed="27.00" length="3.00" width="3.60" shape="298.50,43.79 301.50,43.79"/>
        <lane id=":merge_1_1" index="1" speed="27.00" length="3.00" width="3.60" shape="298.50,47.39 301.50,47.39"/>
    </edge>

    <edge id="accel" from="merge" to="drop" priority="-1">
        <lane id="accel_0" index="0" speed="27.00" length="244.50" width="3.60" acceleration="1" shape="301.50,40.19 546.00,40.19"/>
        <lane id="accel_1" index="1" speed="27.00" length="244.50" width="3.60" shape="301.50,43.79 546.00,43.79"/>
        <lane id="accel_2" index="2" speed="27.00" length="244.50" width="3.60" shape="301.50,47.39 546.00,47.39"/>
    </edge>
    <edge id="down" from="drop" to="end" priority="-1">
        <lane id="down_0" index="0" speed="27.00" length="296.00" width="3.60" shape="554.00,43.79 850.00,43.79"/>
        <lane id="down_1" index="1" speed="27.00" length="296.00" width="3.60" shape="554.00,47.39 850.00,47.39"/>
    </edge>
    <edge id="ramp" from="ramp_start" to="merge" priority="-1" spreadType="center" shape="150.00,0.00 156.85,3.84 163.80,7.49 170.85,10.97 177.98,14.25 185.19,17.35 192.49,20.26 199.86,22.98 207.29,25.51 214.80,27.84 222.35,29.97 229.97,31.90 237.63,33.63 245.33,35.17 253.07,36.50 260.84,37.62 268.64,38.55 276.46,39.27 284.30,39.78 292.15,40.09 300.00,40.19">
        <lane id="ramp_0" index="0" speed="22.00" length="155.57" width="3.60" shape="150.00,0.00 156.85,3.84 163.80,7.49 170.85,10.97 177.98,14.25 185.19,17.35 192.49,20.26 199.86,22.98 207.29,25.51 214.80,27.84 222.35,29.97 229.97,31.90 237.63,33.63 245.33,35.17 253.07,36.50 260.84,37.62 268.64,38.55 276.46,39.27 284.30,39.78 292.15,40.09 298.50,40.17"/>
    </edge>
    <edge id="up" from="start" to="merge" priority="-1">
        <lane id="up_0" index="0" speed="27.00" length="298.50" width="3.60" shape="0.00,43.79 298.50,43.79"/>
        <lane id="up_1" index="1" speed="27.00" length="298.50" width="3.60" shape="0.00,47.39 298.50,47.39"/>
    </edge>

    <junction id="drop" type="priority" x="550.00" y="49.19" incLanes="accel_0 accel_1 accel_2" intLanes=":drop_0_0 :drop_0_1" shape="554.00,49.19 554.00,41.99 550.95,41.06 549.05,39.32 547.81,38.66 546.00,38.39 546.00,49.19">
        <request index="0" response="00" foes="00" cont="0"/>
        <request index="1" response="00" foes="00" cont="0"/>
    </junction>
    <junction id="end" type="dead_end" x="850.00" y="49.19" incLanes="down_0 down_1" intLanes="" shape="850.00,41.99 850.00,49.19"/>
    <junction id="merge" type="priority" x="300.00" y="49.19" incLanes="ramp_0 up_0 up_1" intLanes=":merge_0_0 :merge_1_0 :merge_1_1" shape="301.50,49.19 301.50,38.39 298.50,38.37 298.50,49.19">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>
    <junction id="ramp_start" type="dead_end" x="150.00" y="0.00" incLanes="" intLanes="" shape="149.12,1.57 150.88,-1.57"/>
    <junction id="start" type="dead_end" x="0.00" y="49.19" incLanes="" intLanes="" shape="0.00,49.19 0.00,41.99"/>

    <connection from="accel" to="down" fromLane="1" toLane="0" via=":drop_0_0" dir="s" state="M"/>
    <connection from="accel" to="down" fromLane="2" toLane="1" via=":drop_0_1" dir="s" state="M"/>
    <connection from="ramp" to="accel" fromLane="0" toLane="0" via=":merge_0_0" dir="s" state="M"/>
    <connection from="up" to="accel" fromLane="0" toLane="1" via=":merge_1_0" dir="s" state="M"/>
    <connection from="up" to="accel" fromLane="1" toLane="2" via=":merge_1_1" dir="s" state="M"/>

    <connection from=":drop_0" to="down" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":drop_0" to="down" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":merge_0" to="accel" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":merge_1" to="accel" fromLane="0" toLane="1" dir="s" state="M"/>
    <connection from=":merge_1" to="accel" fromLane="1" toLane="2" dir="s" state="M"/>

</net>
