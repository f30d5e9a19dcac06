<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-14 00:54:15 by Eclipse SUMO netconvert Version 1.15.0
<configuration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="lane_drop.nod.xml"/>
        <edge-files value="lane_drop.edg.xml"/>
        <connection-files value="lane_drop.con.xml"/>
    </input>

    <output>
        <output-file value="lane_drop.net.xml"/>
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

    <location netOffset="0.00,0.00" convBoundary="0.00,0.00,900.00,0.00" origBoundary="0.00,0.00,900.00,0.00" projParameter="!"/>

    <edge id=":drop_0" function="internal">
        <lane id=":drop_0_0" index="0" speed="30.00" length="8.00" width="3.60" shape="596.00,-5.40 604.00,-5.40"/>
        <lane id=":drop_0_1" index="1" speed="30.00" length="8.00" width="3.60" shape="596.00,-1.80 604.00,-1.80"/>
    </edge>

    <edge id="down" from="drop" to="end" priority="-1">
        <lane id="down_0" index="0" speed="30.00" length="296.00" width="3.60" shape="604.00,-5.40 900.00,-5.40"/>
        <lane id="down_1" index="1" speed="30.00" length="296.00" width="3.60" shape="604.00,-1.80 900.00,-1.80"/>
    </edge>
    <edge id="up" from="start" to="drop" priority="-1">
        <lane id="up_0" index="0" speed="30.00" length="596.00" width="3.60" shape="0.00,-9.00 596.00,-9.00"/>
        <lane id="up_1" index="1" speed="30.00" length="596.00" width="3.60" shape="0.00,-5.40 596.00,-5.40"/>
        <lane id="up_2" index="2" speed="30.00" length="596.00" width="3.60" shape="0.00,-1.80 596.00,-1.80"/>
    </edge>

    <junction id="drop" type="priority" x="600.00" y="0.00" incLanes="up_0 up_1 up_2" intLanes=":drop_0_0 :drop_0_1" shape="604.00,0.00 604.00,-7.20 600.95,-8.13 599.05,-9.87 597.81,-10.53 596.00,-10.80 596.00,0.00">
        <request index="0" response="00" foes="00" cont="0"/>
        <request index="1" response="00" foes="00" cont="0"/>
    </junction>
    <junction id="end" type="dead_end" x="900.00" y="0.00" incLanes="down_0 down_1" intLanes="" shape="900.00,-7.20 900.00,0.00"/>
    <junction id="start" type="dead_end" x="0.00" y="0.00" incLanes="" intLanes="" shape="0.00,0.00 0.00,-10.80"/>

    <connection from="up" to="down" fromLane="1" toLane="0" via=":drop_0_0" dir="s" state="M"/>
    <connection from="up" to="down" fromLane="2" toLane="1" via=":drop_0_1" dir="s" state="M"/>

    <connection from=":drop_0" to="down" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":drop_0" to="down" fromLane="1" toLane="1" dir="s" state="M"/>

</net>
