<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-14 03:05:50 by Eclipse SUMO netconvert Version 1.15.0
<configuration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="offramp.nod.xml"/>
        <edge-files value="offramp.edg.xml"/>
        <connection-files value="offramp.con.xml"/>
    </input>

    <output>
        <output-file value="offramp.net.xml"/>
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

    <location netOffset="0.00,82.79" convBoundary="0.00,0.00,1050.00,82.79" origBoundary="0.00,-82.79,1050.00,0.00" projParameter="!"/>

    <edge id=":diverge_0" function="internal">
        <lane id=":diverge_0_0" index="0" speed="27.50" length="2.90" width="3.60" shape="748.55,70.19 751.45,70.17"/>
    </edge>
    <edge id=":diverge_1" function="internal">
        <lane id=":diverge_1_0" index="0" speed="30.00" length="3.02" width="3.60" shape="748.55,73.79 751.51,73.79"/>
        <lane id=":diverge_1_1" index="1" speed="30.00" length="3.02" width="3.60" shape="748.55,77.39 751.57,77.39"/>
        <lane id=":diverge_1_2" index="2" speed="30.00" length="3.02" width="3.60" shape="748.55,80.99 751.64,80.99"/>
    </edge>
    <edge id=":taper_0" function="internal">
        <lane id=":taper_0_0" index="0" speed="30.00" length="8.00" width="3.60" shape="496.00,73.79 504.00,73.79"/>
        <lane id=":taper_0_1" index="1" speed="30.00" length="8.00" width="3.60" shape="496.00,77.39 504.00,77.39"/>
        <lane id=":taper_0_2" index="2" speed="30.00" length="8.00" width="3.60" shape="496.00,80.99 504.00,80.99"/>
    </edge>

    <edge id="decel" from="taper" to="diverge" priority="-1">
        <lane id="decel_0" index="0" speed="30.00" length="244.55" width="3.60" shape="504.00,70.19 748.55,70.19"/>
        <lane id="decel_1" index="1" speed="30.00" length="244.55" width="3.60" shape="504.00,73.79 748.55,73.79"/>
        <lane id="decel_2" index="2" speed="30.00" length="244.55" width="3.60" shape="504.00,77.39 748.55,77.39"/>
        <lane id="decel_3" index="3" speed="30.00" length="244.55" width="3.60" shape="504.00,80.99 748.55,80.99"/>
    </edge>
    <edge id="down" from="diverge" to="end" priority="-1">
        <lane id="down_0" index="0" speed="30.00" length="298.43" width="3.60" shape="751.51,73.79 1050.00,73.79"/>
        <lane id="down_1" index="1" speed="30.00" length="298.43" width="3.60" shape="751.57,77.39 1050.00,77.39"/>
        <lane id="down_2" index="2" speed="30.00" length="298.43" width="3.60" shape="751.64,80.99 1050.00,80.99"/>
    </edge>
    <edge id="exit" from="diverge" to="exit_end" priority="-1" spreadType="center" shape="750.00,70.19 760.47,70.01 770.93,69.46 781.36,68.55 791.75,67.27 802.09,65.63 812.37,63.63 822.58,61.28 832.69,58.57 842.71,55.51 852.61,52.10 862.38,48.35 872.02,44.25 881.51,39.83 890.84,35.07 900.00,30.00 908.98,24.60 917.76,18.90 926.34,12.90 934.70,6.59 942.84,0.00">
        <lane id="exit_0" index="0" speed="25.00" length="207.98" width="3.60" shape="751.45,70.17 760.47,70.01 770.93,69.46 781.36,68.55 791.75,67.27 802.09,65.63 812.37,63.63 822.58,61.28 832.69,58.57 842.71,55.51 852.61,52.10 862.38,48.35 872.02,44.25 881.51,39.83 890.84,35.07 900.00,30.00 908.98,24.60 917.76,18.90 926.34,12.90 934.70,6.59 942.84,0.00"/>
    </edge>
    <edge id="up" from="start" to="taper" priority="-1">
        <lane id="up_0" index="0" speed="30.00" length="496.00" width="3.60" shape="0.00,73.79 496.00,73.79"/>
        <lane id="up_1" index="1" speed="30.00" length="496.00" width="3.60" shape="0.00,77.39 496.00,77.39"/>
        <lane id="up_2" index="2" speed="30.00" length="496.00" width="3.60" shape="0.00,80.99 496.00,80.99"/>
    </edge>

    <junction id="diverge" type="priority" x="750.00" y="82.79" incLanes="decel_0 decel_1 decel_2 decel_3" intLanes=":diverge_0_0 :diverge_1_0 :diverge_1_1 :diverge_1_2" shape="751.67,82.79 751.42,68.37 748.55,68.39 748.55,82.79">
        <request index="0" response="0000" foes="0000" cont="0"/>
        <request index="1" response="0000" foes="0000" cont="0"/>
        <request index="2" response="0000" foes="0000" cont="0"/>
        <request index="3" response="0000" foes="0000" cont="0"/>
    </junction>
    <junction id="end" type="dead_end" x="1050.00" y="82.79" incLanes="down_0 down_1 down_2" intLanes="" shape="1050.00,71.99 1050.00,82.79"/>
    <junction id="exit_end" type="dead_end" x="942.84" y="0.00" incLanes="exit_0" intLanes="" shape="941.71,-1.40 943.97,1.40"/>
    <junction id="start" type="dead_end" x="0.00" y="82.79" incLanes="" intLanes="" shape="0.00,82.79 0.00,71.99"/>
    <junction id="taper" type="priority" x="500.00" y="82.79" incLanes="up_0 up_1 up_2" intLanes=":taper_0_0 :taper_0_1 :taper_0_2" shape="504.00,82.79 504.00,68.39 500.95,69.32 499.05,71.06 497.81,71.72 496.00,71.99 496.00,82.79">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>

    <connection from="decel" to="exit" fromLane="0" toLane="0" via=":diverge_0_0" dir="s" state="M"/>
    <connection from="decel" to="down" fromLane="1" toLane="0" via=":diverge_1_0" dir="s" state="M"/>
    <connection from="decel" to="down" fromLane="2" toLane="1" via=":diverge_1_1" dir="s" state="M"/>
    <connection from="decel" to="down" fromLane="3" toLane="2" via=":diverge_1_2" dir="s" state="M"/>
    <connection from="up" to="decel" fromLane="0" toLane="1" via=":taper_0_0" dir="s" state="M"/>
    <connection from="up" to="decel" fromLane="1" toLane="2" via=":taper_0_1" dir="s" state="M"/>
    <connection from="up" to="decel" fromLane="2" toLane="3" via=":taper_0_2" dir="s" state="M"/>

    <connection from=":diverge_0" to="exit" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":diverge_1" to="down" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":diverge_1" to="down" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":diverge_1" to="down" fromLane="2" toLane="2" dir="s" state="M"/>
    <connection from=":taper_0" to="decel" fromLane="0" toLane="1" dir="s" state="M"/>
    <connection from=":taper_0" to="decel" fromLane="1" toLane="2" dir="s" state="M"/>
    <connection from=":taper_0" to="decel" fromLane="2" toLane="3" dir="s" state="M"/>

</net>
