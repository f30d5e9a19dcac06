<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-13 08:16:33 by Eclipse SUMO netconvert Version 1.15.0
<configuration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="synthetic.nod.xml"/>
        <edge-files value="synthetic.edg.xml"/>
        <connection-files value="synthetic.con.xml"/>
    </input>

    <output>
        <output-file value="synthetic.net.xml"/>
    </output>

    <processing>
        <geometry.min-radius.fix value="false"/>
    </processing>

    <junctions>
        <no-turnarounds value="true"/>
    </junctions>

    <report>
        <no-warnings value="false"/>
    </report>

</configuration>
-->

<net version="1.9" junctionCornerDetail="5" limitTurnSpeed="5.50" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="0.00,45.00" convBoundary="0.00,0.00,398.50,67.00" origBoundary="0.00,-45.00,398.50,22.00" projParameter="!"/>

    <edge id=":drop_0" function="internal">
        <lane id=":drop_0_0" index="0" speed="27.00" length="8.23" width="3.60" shape="246.08,32.40 248.58,32.96 250.10,34.21 251.62,35.48 254.12,36.10"/>
        <lane id=":drop_0_1" index="1" speed="27.00" length="8.23" width="3.60" shape="246.08,36.00 254.12,36.10"/>
        <lane id=":drop_0_2" index="2" speed="27.00" length="8.23" width="3.60" shape="246.08,39.60 254.03,39.70"/>
        <lane id=":drop_0_3" index="3" speed="27.00" length="8.23" width="3.60" shape="246.08,43.20 253.94,43.30"/>
    </edge>
    <edge id=":merge_0" function="internal">
        <lane id=":merge_0_0" index="0" speed="23.50" length="3.27" width="3.60" shape="148.52,32.15 149.48,32.30 150.14,32.37 150.80,32.40 151.77,32.40"/>
    </edge>
    <edge id=":merge_1" function="internal">
        <lane id=":merge_1_0" index="0" speed="27.00" length="3.27" width="3.60" shape="148.50,36.00 151.77,36.00"/>
        <lane id=":merge_1_1" index="1" speed="27.00" length="3.27" width="3.60" shape="148.50,39.60 151.77,39.60"/>
        <lane id=":merge_1_2" index="2" speed="27.00" length="3.27" width="3.60" shape="148.50,43.20 151.77,43.20"/>
    </edge>

    <edge id="accel" from="merge" to="drop" priority="-1">
        <lane id="accel_0" index="0" speed="27.00" length="94.31" width="3.60" acceleration="1" shape="151.77,32.40 246.08,32.40"/>
        <lane id="accel_1" index="1" speed="27.00" length="94.31" width="3.60" shape="151.77,36.00 246.08,36.00"/>
        <lane id="accel_2" index="2" speed="27.00" length="94.31" width="3.60" shape="151.77,39.60 246.08,39.60"/>
        <lane id="accel_3" index="3" speed="27.00" length="94.31" width="3.60" shape="151.77,43.20 246.08,43.20"/>
    </edge>
    <edge id="down" from="drop" to="end" priority="-1" shape="250.00,45.00 275.00,45.62 300.00,47.50 325.00,50.62 350.00,54.98 375.00,60.56 398.50,67.00">
        <lane id="down_0" index="0" speed="27.00" length="148.05" width="3.60" shape="254.12,36.10 275.45,36.63 300.90,38.54 326.33,41.72 351.75,46.15 377.17,51.82 400.88,58.32"/>
        <lane id="down_1" index="1" speed="27.00" length="148.05" width="3.60" shape="254.03,39.70 275.27,40.23 300.54,42.13 325.80,45.28 351.05,49.68 376.30,55.32 399.93,61.79"/>
        <lane id="down_2" index="2" speed="27.00" length="148.05" width="3.60" shape="253.94,43.30 275.09,43.82 300.18,45.71 325.27,48.84 350.35,53.21 375.43,58.81 398.98,65.26"/>
    </edge>
    <edge id="ramp" from="ramp" to="merge" priority="-1" shape="40.00,0.00 90.00,25.00 150.00,34.20">
        <lane id="ramp_0" index="0" speed="20.00" length="114.26" width="3.60" shape="40.80,-1.61 90.55,23.26 148.52,32.15"/>
    </edge>
    <edge id="up" from="start" to="merge" priority="-1">
        <lane id="up_0" index="0" speed="27.00" length="148.50" width="3.60" shape="0.00,36.00 148.50,36.00"/>
        <lane id="up_1" index="1" speed="27.00" length="148.50" width="3.60" shape="0.00,39.60 148.50,39.60"/>
        <lane id="up_2" index="2" speed="27.00" length="148.50" width="3.60" shape="0.00,43.20 148.50,43.20"/>
    </edge>

    <junction id="drop" type="priority" x="250.00" y="45.00" incLanes="accel_0 accel_1 accel_2 accel_3" intLanes=":drop_0_0 :drop_0_1 :drop_0_2 :drop_0_3" shape="253.89,45.10 254.16,34.30 251.08,33.29 250.12,32.41 249.16,31.53 247.92,30.87 246.08,30.60 246.08,45.00">
        <request index="0" response="0010" foes="0010" cont="0"/>
        <request index="1" response="0000" foes="0001" cont="0"/>
        <request index="2" response="0000" foes="0000" cont="0"/>
        <request index="3" response="0000" foes="0000" cont="0"/>
    </junction>
    <junction id="end" type="dead_end" x="398.50" y="67.00" incLanes="down_0 down_1 down_2" intLanes="" shape="401.35,56.58 398.50,67.00"/>
    <junction id="merge" type="priority" x="150.00" y="45.00" incLanes="ramp_0 up_0 up_1 up_2" intLanes=":merge_0_0 :merge_1_0 :merge_1_1 :merge_1_2" shape="151.77,45.00 151.77,30.60 150.66,30.59 150.28,30.57 149.89,30.53 149.42,30.47 148.79,30.37 148.25,33.93 148.50,34.20 148.50,45.00">
        <request index="0" response="0000" foes="0000" cont="0"/>
        <request index="1" response="0000" foes="0000" cont="0"/>
        <request index="2" response="0000" foes="0000" cont="0"/>
        <request index="3" response="0000" foes="0000" cont="0"/>
    </junction>
    <junction id="ramp" type="dead_end" x="40.00" y="0.00" incLanes="" intLanes="" shape="40.00,0.00 41.61,-3.22"/>
    <junction id="start" type="dead_end" x="0.00" y="45.00" incLanes="" intLanes="" shape="0.00,45.00 0.00,34.20"/>

    <connection from="accel" to="down" fromLane="0" toLane="0" via=":drop_0_0" dir="s" state="m"/>
    <connection from="accel" to="down" fromLane="1" toLane="0" keepClear="0" via=":drop_0_1" dir="s" state="M"/>
    <connection from="accel" to="down" fromLane="2" toLane="1" keepClear="0" via=":drop_0_2" dir="s" state="M"/>
    <connection from="accel" to="down" fromLane="3" toLane="2" keepClear="0" via=":drop_0_3" dir="s" state="M"/>
    <connection from="ramp" to="accel" fromLane="0" toLane="0" via=":merge_0_0" dir="s" state="M"/>
    <connection from="up" to="accel" fromLane="0" toLane="1" via=":merge_1_0" dir="s" state="M"/>
    <connection from="up" to="accel" fromLane="1" toLane="2" via=":merge_1_1" dir="s" state="M"/>
    <connection from="up" to="accel" fromLane="2" toLane="3" via=":merge_1_2" dir="s" state="M"/>

    <connection from=":drop_0" to="down" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":drop_0" to="down" fromLane="1" toLane="0" dir="s" state="M"/>
    <connection from=":drop_0" to="down" fromLane="2" toLane="1" dir="s" state="M"/>
    <connection from=":drop_0" to="down" fromLane="3" toLane="2" dir="s" state="M"/>
    <connection from=":merge_0" to="accel" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":merge_1" to="accel" fromLane="0" toLane="1" dir="s" state="M"/>
    <connection from=":merge_1" to="accel" fromLane="1" toLane="2" dir="s" state="M"/>
    <connection from=":merge_1" to="accel" fromLane="2" toLane="3" dir="s" state="M"/>

</net>
