<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-14 00:54:15 by Eclipse SUMO netconvert Version 1.15.0
<configuration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="cloverleaf.nod.xml"/>
        <edge-files value="cloverleaf.edg.xml"/>
        <connection-files value="cloverleaf.con.xml"/>
    </input>

    <output>
        <output-file value="cloverleaf.net.xml"/>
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

    <location netOffset="0.00,115.40" convBoundary="0.00,0.00,1000.00,115.40" origBoundary="0.00,-115.40,1000.00,0.00" projParameter="!"/>

    <edge id=":diverge_0" function="internal">
        <lane id=":diverge_0_0" index="0" speed="26.68" length="28.11" width="3.60" shape="695.96,110.00 703.85,109.51 711.78,108.25 718.66,106.55 723.42,104.76"/>
    </edge>
    <edge id=":diverge_1" function="internal">
        <lane id=":diverge_1_0" index="0" speed="33.00" length="27.88" width="3.60" shape="695.96,110.00 723.84,110.00"/>
        <lane id=":diverge_1_1" index="1" speed="33.00" length="27.88" width="3.60" shape="695.96,113.60 723.84,113.60"/>
    </edge>
    <edge id=":loop_end_0" function="internal">
        <lane id=":loop_end_0_0" index="0" speed="33.00" length="0.20" width="3.60" shape="645.00,54.90 645.00,55.10"/>
    </edge>

    <edge id="cross" from="loop_end" to="cross_end" priority="-1" spreadType="center">
        <lane id="cross_0" index="0" speed="33.00" length="39.90" width="3.60" shape="645.00,55.10 645.00,95.00"/>
    </edge>
    <edge id="loop" from="diverge" to="loop_end" priority="-1" spreadType="center" shape="700.00,110.00 704.79,109.79 709.55,109.16 714.24,108.13 718.81,106.68 723.24,104.85 727.50,102.63 731.55,100.05 735.35,97.13 738.89,93.89 742.13,90.35 745.05,86.55 747.63,82.50 749.85,78.24 751.68,73.81 753.13,69.24 754.16,64.55 754.79,59.79 755.00,55.00 754.79,50.21 754.16,45.45 753.13,40.76 751.68,36.19 749.85,31.76 747.63,27.50 745.05,23.45 742.13,19.65 738.89,16.11 735.35,12.87 731.55,9.95 727.50,7.37 723.24,5.15 718.81,3.32 714.24,1.87 709.55,0.84 704.79,0.21 700.00,0.00 695.21,0.21 690.45,0.84 685.76,1.87 681.19,3.32 676.76,5.15 672.50,7.37 668.45,9.95 664.65,12.87 661.11,16.11 657.87,19.65 654.95,23.45 652.37,27.50 650.15,31.76 648.32,36.19 646.87,40.76 645.84,45.45 645.21,50.21 645.00,55.00">
        <lane id="loop_0" index="0" speed="33.00" length="234.81" width="3.60" shape="723.42,104.76 727.50,102.63 731.55,100.05 735.35,97.13 738.89,93.89 742.13,90.35 745.05,86.55 747.63,82.50 749.85,78.24 751.68,73.81 753.13,69.24 754.16,64.55 754.79,59.79 755.00,55.00 754.79,50.21 754.16,45.45 753.13,40.76 751.68,36.19 749.85,31.76 747.63,27.50 745.05,23.45 742.13,19.65 738.89,16.11 735.35,12.87 731.55,9.95 727.50,7.37 723.24,5.15 718.81,3.32 714.24,1.87 709.55,0.84 704.79,0.21 700.00,0.00 695.21,0.21 690.45,0.84 685.76,1.87 681.19,3.32 676.76,5.15 672.50,7.37 668.45,9.95 664.65,12.87 661.11,16.11 657.87,19.65 654.95,23.45 652.37,27.50 650.15,31.76 648.32,36.19 646.87,40.76 645.84,45.45 645.21,50.21 645.00,54.90"/>
    </edge>
    <edge id="main_in" from="start" to="diverge" priority="-1">
        <lane id="main_in_0" index="0" speed="33.00" length="695.96" width="3.60" shape="0.00,110.00 695.96,110.00"/>
        <lane id="main_in_1" index="1" speed="33.00" length="695.96" width="3.60" shape="0.00,113.60 695.96,113.60"/>
    </edge>
    <edge id="main_out" from="diverge" to="end" priority="-1">
        <lane id="main_out_0" index="0" speed="33.00" length="276.16" width="3.60" shape="723.84,110.00 1000.00,110.00"/>
        <lane id="main_out_1" index="1" speed="33.00" length="276.16" width="3.60" shape="723.84,113.60 1000.00,113.60"/>
    </edge>

    <junction id="cross_end" type="dead_end" x="645.00" y="95.00" incLanes="cross_0" intLanes="" shape="646.80,95.00 643.20,95.00"/>
    <junction id="diverge" type="priority" x="700.00" y="115.40" incLanes="main_in_0 main_in_1" intLanes=":diverge_0_0 :diverge_1_0 :diverge_1_1" shape="723.84,115.40 723.84,108.20 723.54,106.67 723.29,102.79 717.95,105.43 713.81,107.06 710.22,107.91 706.49,108.23 701.96,108.25 695.96,108.20 695.96,115.40">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>
    <junction id="end" type="dead_end" x="1000.00" y="115.40" incLanes="main_out_0 main_out_1" intLanes="" shape="1000.00,108.20 1000.00,115.40"/>
    <junction id="loop_end" type="priority" x="645.00" y="55.00" incLanes="loop_0" intLanes=":loop_end_0_0" shape="643.20,55.10 646.80,55.10 646.80,54.98 643.21,54.82">
        <request index="0" response="0" foes="0" cont="0"/>
    </junction>
    <junction id="start" type="dead_end" x="0.00" y="115.40" incLanes="" intLanes="" shape="0.00,115.40 0.00,108.20"/>

    <connection from="loop" to="cross" fromLane="0" toLane="0" via=":loop_end_0_0" dir="s" state="M"/>
    <connection from="main_in" to="loop" fromLane="0" toLane="0" via=":diverge_0_0" dir="s" state="M"/>
    <connection from="main_in" to="main_out" fromLane="0" toLane="0" via=":diverge_1_0" dir="s" state="M"/>
    <connection from="main_in" to="main_out" fromLane="1" toLane="1" via=":diverge_1_1" dir="s" state="M"/>

    <connection from=":diverge_0" to="loop" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":diverge_1" to="main_out" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":diverge_1" to="main_out" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":loop_end_0" to="cross" fromLane="0" toLane="0" dir="s" state="M"/>

</net>
