<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-14 01:08:18 by Eclipse SUMO netconvert Version 1.15.0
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

    <location netOffset="0.00,79.19" convBoundary="0.00,0.00,900.00,79.19" origBoundary="0.00,-79.19,900.00,0.00" projParameter="!"/>

    <edge id=":diverge_0" function="internal">
        <lane id=":diverge_0_0" index="0" speed="27.50" length="7.93" width="3.60" shape="596.03,70.19 603.96,70.12"/>
    </edge>
    <edge id=":diverge_1" function="internal">
        <lane id=":diverge_1_0" index="0" speed="30.00" length="7.99" width="3.60" shape="596.03,70.19 603.97,70.19"/>
        <lane id=":diverge_1_1" index="1" speed="30.00" length="7.99" width="3.60" shape="596.03,73.79 604.03,73.79"/>
        <lane id=":diverge_1_2" index="2" speed="30.00" length="7.99" width="3.60" shape="596.03,77.39 604.09,77.39"/>
    </edge>

    <edge id="down" from="diverge" to="end" priority="-1">
        <lane id="down_0" index="0" speed="30.00" length="295.97" width="3.60" shape="603.97,70.19 900.00,70.19"/>
        <lane id="down_1" index="1" speed="30.00" length="295.97" width="3.60" shape="604.03,73.79 900.00,73.79"/>
        <lane id="down_2" index="2" speed="30.00" length="295.97" width="3.60" shape="604.09,77.39 900.00,77.39"/>
    </edge>
    <edge id="exit" from="diverge" to="exit_end" priority="-1" spreadType="center" shape="600.00,70.19 610.47,70.01 620.93,69.46 631.36,68.55 641.75,67.27 652.09,65.63 662.37,63.63 672.58,61.28 682.69,58.57 692.71,55.51 702.61,52.10 712.38,48.35 722.02,44.25 731.51,39.83 740.84,35.07 750.00,30.00 758.98,24.60 767.76,18.90 776.34,12.90 784.70,6.59 792.84,0.00">
        <lane id="exit_0" index="0" speed="25.00" length="205.47" width="3.60" shape="603.96,70.12 610.47,70.01 620.93,69.46 631.36,68.55 641.75,67.27 652.09,65.63 662.37,63.63 672.58,61.28 682.69,58.57 692.71,55.51 702.61,52.10 712.38,48.35 722.02,44.25 731.51,39.83 740.84,35.07 750.00,30.00 758.98,24.60 767.76,18.90 776.34,12.90 784.70,6.59 792.84,-0.00"/>
    </edge>
    <edge id="up" from="start" to="diverge" priority="-1">
        <lane id="up_0" index="0" speed="30.00" length="596.03" width="3.60" shape="0.00,70.19 596.03,70.19"/>
        <lane id="up_1" index="1" speed="30.00" length="596.03" width="3.60" shape="0.00,73.79 596.03,73.79"/>
        <lane id="up_2" index="2" speed="30.00" length="596.03" width="3.60" shape="0.00,77.39 596.03,77.39"/>
    </edge>

    <junction id="diverge" type="priority" x="600.00" y="79.19" incLanes="up_0 up_1 up_2" intLanes=":diverge_0_0 :diverge_1_0 :diverge_1_1 :diverge_1_2" shape="604.12,79.19 603.93,68.32 596.03,68.39 596.03,79.19">
        <request index="0" response="0000" foes="0000" cont="0"/>
        <request index="1" response="0000" foes="0000" cont="0"/>
        <request index="2" response="0000" foes="0000" cont="0"/>
        <request index="3" response="0000" foes="0000" cont="0"/>
    </junction>
    <junction id="end" type="dead_end" x="900.00" y="79.19" incLanes="down_0 down_1 down_2" intLanes="" shape="900.00,68.39 900.00,79.19"/>
    <junction id="exit_end" type="dead_end" x="792.84" y="0.00" incLanes="exit_0" intLanes="" shape="791.71,-1.40 793.97,1.40"/>
    <junction id="start" type="dead_end" x="0.00" y="79.19" incLanes="" intLanes="" shape="0.00,79.19 0.00,68.39"/>

    <connection from="up" to="exit" fromLane="0" toLane="0" via=":diverge_0_0" dir="s" state="M"/>
    <connection from="up" to="down" fromLane="0" toLane="0" via=":diverge_1_0" dir="s" state="M"/>
    <connection from="up" to="down" fromLane="1" toLane="1" via=":diverge_1_1" dir="s" state="M"/>
    <connection from="up" to="down" fromLane="2" toLane="2" via=":diverge_1_2" dir="s" state="M"/>

    <connection from=":diverge_0" to="exit" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":diverge_1" to="down" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":diverge_1" to="down" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":diverge_1" to="down" fromLane="2" toLane="2" dir="s" state="M"/>

</net>
