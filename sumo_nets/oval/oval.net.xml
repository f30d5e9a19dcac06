<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-15 05:48:41 by Eclipse SUMO netconvert Version 1.15.0
<configuration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="oval.nod.xml"/>
        <edge-files value="oval.edg.xml"/>
    </input>

    <output>
        <output-file value="oval.net.xml"/>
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

    <location netOffset="300.00,0.00" convBoundary="0.00,0.00,1000.00,600.00" origBoundary="-300.00,0.00,700.00,600.00" projParameter="!"/>

    <edge id=":north_east_0" function="internal">
        <lane id=":north_east_0_0" index="0" speed="33.00" length="0.43" width="3.60" shape="700.37,603.59 699.79,603.60"/>
        <lane id=":north_east_0_1" index="1" speed="33.00" length="0.43" width="3.60" shape="700.21,599.99 699.79,600.00"/>
        <lane id=":north_east_0_2" index="2" speed="33.00" length="0.43" width="3.60" shape="700.06,596.39 699.79,596.40"/>
    </edge>
    <edge id=":north_west_0" function="internal">
        <lane id=":north_west_0_0" index="0" speed="33.00" length="0.43" width="3.60" shape="300.21,603.60 299.63,603.59"/>
        <lane id=":north_west_0_1" index="1" speed="33.00" length="0.43" width="3.60" shape="300.21,600.00 299.79,599.99"/>
        <lane id=":north_west_0_2" index="2" speed="33.00" length="0.43" width="3.60" shape="300.21,596.40 299.94,596.39"/>
    </edge>
    <edge id=":south_east_0" function="internal">
        <lane id=":south_east_0_0" index="0" speed="33.00" length="0.43" width="3.60" shape="699.79,-3.60 700.37,-3.59"/>
        <lane id=":south_east_0_1" index="1" speed="33.00" length="0.43" width="3.60" shape="699.79,0.00 700.21,0.01"/>
        <lane id=":south_east_0_2" index="2" speed="33.00" length="0.43" width="3.60" shape="699.79,3.60 700.06,3.61"/>
    </edge>
    <edge id=":south_west_0" function="internal">
        <lane id=":south_west_0_0" index="0" speed="33.00" length="0.43" width="3.60" shape="299.63,-3.59 300.21,-3.60"/>
        <lane id=":south_west_0_1" index="1" speed="33.00" length="0.43" width="3.60" shape="299.79,0.01 300.21,0.00"/>
        <lane id=":south_west_0_2" index="2" speed="33.00" length="0.43" width="3.60" shape="299.94,3.61 300.21,3.60"/>
    </edge>

    <edge id="east" from="south_east" to="north_east" priority="-1" spreadType="center" shape="700.00,0.00 726.15,1.14 752.09,4.56 777.65,10.22 802.61,18.09 826.79,28.11 850.00,40.19 872.07,54.25 892.84,70.19 912.13,87.87 929.81,107.16 945.75,127.93 959.81,150.00 971.89,173.21 981.91,197.39 989.78,222.35 995.44,247.91 998.86,273.85 1000.00,300.00 998.86,326.15 995.44,352.09 989.78,377.65 981.91,402.61 971.89,426.79 959.81,450.00 945.75,472.07 929.81,492.84 912.13,512.13 892.84,529.81 872.07,545.75 850.00,559.81 826.79,571.89 802.61,581.91 777.65,589.78 752.09,595.44 726.15,598.86 700.00,600.00">
        <lane id="east_0" index="0" speed="33.00" length="941.75" width="3.60" shape="700.37,-3.59 726.46,-2.45 752.72,1.01 778.58,6.74 803.84,14.70 828.31,24.84 851.80,37.07 874.14,51.30 895.16,67.43 914.68,85.32 932.57,104.84 948.70,125.86 962.93,148.20 975.16,171.69 985.30,196.16 993.26,221.42 998.99,247.28 1002.45,273.54 1003.60,300.00 1002.45,326.46 998.99,352.72 993.26,378.58 985.30,403.84 975.16,428.31 962.93,451.80 948.70,474.14 932.57,495.16 914.68,514.68 895.16,532.57 874.14,548.70 851.80,562.93 828.31,575.16 803.84,585.30 778.58,593.26 752.72,598.99 726.46,602.45 700.37,603.59"/>
        <lane id="east_1" index="1" speed="33.00" length="941.75" width="3.60" shape="700.21,0.01 726.15,1.14 752.09,4.56 777.65,10.22 802.61,18.09 826.79,28.11 850.00,40.19 872.07,54.25 892.84,70.19 912.13,87.87 929.81,107.16 945.75,127.93 959.81,150.00 971.89,173.21 981.91,197.39 989.78,222.35 995.44,247.91 998.86,273.85 1000.00,300.00 998.86,326.15 995.44,352.09 989.78,377.65 981.91,402.61 971.89,426.79 959.81,450.00 945.75,472.07 929.81,492.84 912.13,512.13 892.84,529.81 872.07,545.75 850.00,559.81 826.79,571.89 802.61,581.91 777.65,589.78 752.09,595.44 726.15,598.86 700.21,599.99"/>
        <lane id="east_2" index="2" speed="33.00" length="941.75" width="3.60" shape="700.06,3.61 725.84,4.73 751.46,8.11 776.72,13.70 801.38,21.48 825.27,31.38 848.20,43.31 870.00,57.20 890.52,72.95 909.58,90.42 927.05,109.48 942.80,130.00 956.69,151.80 968.62,174.73 978.52,198.62 986.30,223.28 991.89,248.54 995.27,274.16 996.40,300.00 995.27,325.84 991.89,351.46 986.30,376.72 978.52,401.38 968.62,425.27 956.69,448.20 942.80,470.00 927.05,490.52 909.58,509.58 890.52,527.05 870.00,542.80 848.20,556.69 825.27,568.62 801.38,578.52 776.72,586.30 751.46,591.89 725.84,595.27 700.06,596.39"/>
    </edge>
    <edge id="north" from="north_east" to="north_west" priority="-1" spreadType="center">
        <lane id="north_0" index="0" speed="33.00" length="399.57" width="3.60" shape="699.79,603.60 300.21,603.60"/>
        <lane id="north_1" index="1" speed="33.00" length="399.57" width="3.60" shape="699.79,600.00 300.21,600.00"/>
        <lane id="north_2" index="2" speed="33.00" length="399.57" width="3.60" shape="699.79,596.40 300.21,596.40"/>
    </edge>
    <edge id="south" from="south_west" to="south_east" priority="-1" spreadType="center">
        <lane id="south_0" index="0" speed="33.00" length="399.57" width="3.60" shape="300.21,-3.60 699.79,-3.60"/>
        <lane id="south_1" index="1" speed="33.00" length="399.57" width="3.60" shape="300.21,0.00 699.79,0.00"/>
        <lane id="south_2" index="2" speed="33.00" length="399.57" width="3.60" shape="300.21,3.60 699.79,3.60"/>
    </edge>
    <edge id="west" from="north_west" to="south_west" priority="-1" spreadType="center" shape="300.00,600.00 273.85,598.86 247.91,595.44 222.35,589.78 197.39,581.91 173.21,571.89 150.00,559.81 127.93,545.75 107.16,529.81 87.87,512.13 70.19,492.84 54.25,472.07 40.19,450.00 28.11,426.79 18.09,402.61 10.22,377.65 4.56,352.09 1.14,326.15 0.00,300.00 1.14,273.85 4.56,247.91 10.22,222.35 18.09,197.39 28.11,173.21 40.19,150.00 54.25,127.93 70.19,107.16 87.87,87.87 107.16,70.19 127.93,54.25 150.00,40.19 173.21,28.11 197.39,18.09 222.35,10.22 247.91,4.56 273.85,1.14 300.00,0.00">
        <lane id="west_0" index="0" speed="33.00" length="941.75" width="3.60" shape="299.63,603.59 273.54,602.45 247.28,598.99 221.42,593.26 196.16,585.30 171.69,575.16 148.20,562.93 125.86,548.70 104.84,532.57 85.32,514.68 67.43,495.16 51.30,474.14 37.07,451.80 24.84,428.31 14.70,403.84 6.74,378.58 1.01,352.72 -2.45,326.46 -3.60,300.00 -2.45,273.54 1.01,247.28 6.74,221.42 14.70,196.16 24.84,171.69 37.07,148.20 51.30,125.86 67.43,104.84 85.32,85.32 104.84,67.43 125.86,51.30 148.20,37.07 171.69,24.84 196.16,14.70 221.42,6.74 247.28,1.01 273.54,-2.45 299.63,-3.59"/>
        <lane id="west_1" index="1" speed="33.00" length="941.75" width="3.60" shape="299.79,599.99 273.85,598.86 247.91,595.44 222.35,589.78 197.39,581.91 173.21,571.89 150.00,559.81 127.93,545.75 107.16,529.81 87.87,512.13 70.19,492.84 54.25,472.07 40.19,450.00 28.11,426.79 18.09,402.61 10.22,377.65 4.56,352.09 1.14,326.15 0.00,300.00 1.14,273.85 4.56,247.91 10.22,222.35 18.09,197.39 28.11,173.21 40.19,150.00 54.25,127.93 70.19,107.16 87.87,87.87 107.16,70.19 127.93,54.25 150.00,40.19 173.21,28.11 197.39,18.09 222.35,10.22 247.91,4.56 273.85,1.14 299.79,0.01"/>
        <lane id="west_2" index="2" speed="33.00" length="941.75" width="3.60" shape="299.94,596.39 274.16,595.27 248.54,591.89 223.28,586.30 198.62,578.52 174.73,568.62 151.80,556.69 130.00,542.80 109.48,527.05 90.42,509.58 72.95,490.52 57.20,470.00 43.31,448.20 31.38,425.27 21.48,401.38 13.70,376.72 8.11,351.46 4.73,325.84 3.60,300.00 4.73,274.16 8.11,248.54 13.70,223.28 21.48,198.62 31.38,174.73 43.31,151.80 57.20,130.00 72.95,109.48 90.42,90.42 109.48,72.95 130.00,57.20 151.80,43.31 174.73,31.38 198.62,21.48 223.28,13.70 248.54,8.11 274.16,4.73 299.94,3.61"/>
    </edge>

    <junction id="north_east" type="priority" x="700.00" y="600.00" incLanes="east_0 east_1 east_2" intLanes=":north_east_0_0 :north_east_0_1 :north_east_0_2" shape="700.45,605.39 699.98,594.60 699.79,594.60 699.79,605.40">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>
    <junction id="north_west" type="priority" x="300.00" y="600.00" incLanes="north_0 north_1 north_2" intLanes=":north_west_0_0 :north_west_0_1 :north_west_0_2" shape="300.21,605.40 300.21,594.60 300.02,594.60 299.55,605.39">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>
    <junction id="south_east" type="priority" x="700.00" y="0.00" incLanes="south_0 south_1 south_2" intLanes=":south_east_0_0 :south_east_0_1 :south_east_0_2" shape="699.98,5.40 700.45,-5.39 699.79,-5.40 699.79,5.40">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>
    <junction id="south_west" type="priority" x="300.00" y="0.00" incLanes="west_0 west_1 west_2" intLanes=":south_west_0_0 :south_west_0_1 :south_west_0_2" shape="300.21,5.40 300.21,-5.40 299.55,-5.39 300.02,5.40">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>

    <connection from="east" to="north" fromLane="0" toLane="0" via=":north_east_0_0" dir="s" state="M"/>
    <connection from="east" to="north" fromLane="1" toLane="1" via=":north_east_0_1" dir="s" state="M"/>
    <connection from="east" to="north" fromLane="2" toLane="2" via=":north_east_0_2" dir="s" state="M"/>
    <connection from="north" to="west" fromLane="0" toLane="0" via=":north_west_0_0" dir="s" state="M"/>
    <connection from="north" to="west" fromLane="1" toLane="1" via=":north_west_0_1" dir="s" state="M"/>
    <connection from="north" to="west" fromLane="2" toLane="2" via=":north_west_0_2" dir="s" state="M"/>
    <connection from="south" to="east" fromLane="0" toLane="0" via=":south_east_0_0" dir="s" state="M"/>
    <connection from="south" to="east" fromLane="1" toLane="1" via=":south_east_0_1" dir="s" state="M"/>
    <connection from="south" to="east" fromLane="2" toLane="2" via=":south_east_0_2" dir="s" state="M"/>
    <connection from="west" to="south" fromLane="0" toLane="0" via=":south_west_0_0" dir="s" state="M"/>
    <connection from="west" to="south" fromLane="1" toLane="1" via=":south_west_0_1" dir="s" state="M"/>
    <connection from="west" to="south" fromLane="2" toLane="2" via=":south_west_0_2" dir="s" state="M"/>

    <connection from=":north_east_0" to="north" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":north_east_0" to="north" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":north_east_0" to="north" fromLane="2" toLane="2" dir="s" state="M"/>
    <connection from=":north_west_0" to="west" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":north_west_0" to="west" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":north_west_0" to="west" fromLane="2" toLane="2" dir="s" state="M"/>
    <connection from=":south_east_0" to="east" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":south_east_0" to="east" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":south_east_0" to="east" fromLane="2" toLane="2" dir="s" state="M"/>
    <connection from=":south_west_0" to="south" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":south_west_0" to="south" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":south_west_0" to="south" fromLane="2" toLane="2" dir="s" state="M"/>

</net>
