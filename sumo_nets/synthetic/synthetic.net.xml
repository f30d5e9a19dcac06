<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-13 08:30:23 by Eclipse SUMO netconvert Version 1.15.0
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

    <location netOffset="0.00,26.42" convBoundary="0.00,0.00,395.46,62.09" origBoundary="0.00,-26.42,395.46,35.67" projParameter="!"/>

    <edge id=":merge_0" function="internal">
        <lane id=":merge_0_0" index="0" speed="24.50" length="3.00" width="3.60" shape="148.50,13.83 151.50,13.82"/>
    </edge>
    <edge id=":merge_1" function="internal">
        <lane id=":merge_1_0" index="0" speed="27.00" length="3.00" width="3.60" shape="148.50,17.42 151.50,17.42"/>
        <lane id=":merge_1_1" index="1" speed="27.00" length="3.00" width="3.60" shape="148.50,21.02 151.50,21.02"/>
        <lane id=":merge_1_2" index="2" speed="27.00" length="3.00" width="3.60" shape="148.50,24.62 151.50,24.62"/>
    </edge>

    <edge id="down" from="merge" to="end" priority="-1" shape="150.00,26.42 210.00,26.42 215.00,26.44 220.00,26.52 225.00,26.64 229.99,26.82 234.99,27.04 239.98,27.32 244.97,27.64 249.96,28.02 254.94,28.44 259.92,28.92 264.89,29.44 269.86,30.02 274.82,30.64 279.77,31.31 284.72,32.03 289.66,32.81 294.59,33.63 299.51,34.50 304.43,35.42 309.33,36.39 314.23,37.40 319.11,38.47 323.99,39.59 328.85,40.75 333.70,41.96 338.54,43.23 343.37,44.53 348.18,45.89 352.98,47.30 357.76,48.75 362.53,50.25 367.28,51.80 372.02,53.40 376.74,55.04 381.45,56.73 386.14,58.47 390.81,60.26 395.46,62.09">
        <lane id="down_0" index="0" speed="27.00" length="251.20" width="3.60" acceleration="1" shape="151.50,13.82 210.00,13.82 215.13,13.84 220.25,13.92 225.38,14.05 230.49,14.23 235.62,14.46 240.74,14.74 245.85,15.07 250.97,15.46 256.07,15.89 261.18,16.38 266.28,16.92 271.37,17.51 276.45,18.15 281.52,18.83 286.61,19.57 291.68,20.37 296.72,21.21 301.77,22.10 306.81,23.05 311.83,24.04 316.85,25.08 321.87,26.18 326.86,27.32 331.84,28.51 336.82,29.75 341.78,31.05 346.72,32.38 351.67,33.78 356.58,35.23 361.48,36.71 366.37,38.25 371.25,39.84 376.10,41.48 380.94,43.16 385.77,44.89 390.59,46.68 395.37,48.51 400.07,50.37"/>
        <lane id="down_1" index="1" speed="27.00" length="251.20" width="3.60" shape="151.50,17.42 210.00,17.42 215.09,17.44 220.18,17.52 225.27,17.64 230.35,17.83 235.44,18.05 240.52,18.34 245.60,18.66 250.68,19.05 255.75,19.48 260.82,19.97 265.88,20.49 270.94,21.09 275.98,21.72 281.02,22.40 286.07,23.13 291.10,23.93 296.11,24.76 301.12,25.65 306.13,26.58 311.11,27.57 316.10,28.60 321.08,29.69 326.04,30.83 330.98,32.01 335.93,33.24 340.85,34.53 345.76,35.85 350.67,37.24 355.55,38.68 360.42,40.15 365.28,41.68 370.12,43.26 374.94,44.89 379.74,46.55 384.54,48.28 389.32,50.05 394.07,51.87 398.76,53.72"/>
        <lane id="down_2" index="2" speed="27.00" length="251.20" width="3.60" shape="151.50,21.02 210.00,21.02 215.05,21.04 220.11,21.12 225.16,21.24 230.21,21.42 235.26,21.65 240.30,21.93 245.35,22.25 250.39,22.64 255.43,23.06 260.46,23.55 265.48,24.07 270.51,24.66 275.52,25.29 280.52,25.96 285.53,26.69 290.52,27.48 295.50,28.31 300.48,29.19 305.45,30.12 310.40,31.10 315.35,32.12 320.29,33.20 325.22,34.33 330.13,35.50 335.04,36.73 339.93,38.01 344.81,39.32 349.68,40.70 354.52,42.13 359.35,43.59 364.18,45.11 368.98,46.67 373.77,48.29 378.54,49.95 383.30,51.66 388.05,53.42 392.77,55.23 397.44,57.07"/>
        <lane id="down_3" index="3" speed="27.00" length="251.20" width="3.60" shape="151.50,24.62 210.00,24.62 215.02,24.64 220.04,24.72 225.05,24.84 230.06,25.02 235.08,25.24 240.09,25.52 245.10,25.84 250.10,26.23 255.10,26.65 260.10,27.13 265.09,27.65 270.08,28.23 275.05,28.86 280.02,29.53 284.99,30.25 289.95,31.03 294.89,31.86 299.83,32.73 304.77,33.65 309.69,34.63 314.60,35.64 319.50,36.71 324.40,37.84 329.28,39.00 334.15,40.22 339.00,41.49 343.85,42.79 348.68,44.16 353.49,45.58 358.29,47.03 363.08,48.54 367.85,50.09 372.60,51.70 377.34,53.34 382.07,55.04 386.78,56.79 391.46,58.58 396.12,60.42"/>
    </edge>
    <edge id="ramp" from="ramp" to="merge" priority="-1" shape="29.36,0.00 39.05,2.48 48.79,4.75 58.58,6.81 68.40,8.66 78.27,10.29 88.17,11.70 98.10,12.90 108.05,13.88 118.02,14.64 128.01,15.18 138.00,15.51 148.00,15.62">
        <lane id="ramp_0" index="0" speed="22.00" length="120.05" width="3.60" shape="29.81,-1.74 39.48,0.73 49.18,2.99 58.93,5.04 68.71,6.89 78.54,8.51 88.40,9.92 98.30,11.11 108.21,12.09 118.14,12.84 128.09,13.38 138.04,13.71 148.50,13.83"/>
    </edge>
    <edge id="up" from="start" to="merge" priority="-1">
        <lane id="up_0" index="0" speed="27.00" length="148.50" width="3.60" shape="0.00,17.42 148.50,17.42"/>
        <lane id="up_1" index="1" speed="27.00" length="148.50" width="3.60" shape="0.00,21.02 148.50,21.02"/>
        <lane id="up_2" index="2" speed="27.00" length="148.50" width="3.60" shape="0.00,24.62 148.50,24.62"/>
    </edge>

    <junction id="end" type="dead_end" x="395.46" y="62.09" incLanes="down_0 down_1 down_2 down_3" intLanes="" shape="400.73,48.69 395.46,62.09"/>
    <junction id="merge" type="priority" x="150.00" y="26.42" incLanes="ramp_0 up_0 up_1 up_2" intLanes=":merge_0_0 :merge_1_0 :merge_1_1 :merge_1_2" shape="151.50,26.42 151.50,12.02 148.50,12.03 148.50,26.42">
        <request index="0" response="0000" foes="0000" cont="0"/>
        <request index="1" response="0000" foes="0000" cont="0"/>
        <request index="2" response="0000" foes="0000" cont="0"/>
        <request index="3" response="0000" foes="0000" cont="0"/>
    </junction>
    <junction id="ramp" type="dead_end" x="29.36" y="0.00" incLanes="" intLanes="" shape="29.36,0.00 30.25,-3.49"/>
    <junction id="start" type="dead_end" x="0.00" y="26.42" incLanes="" intLanes="" shape="0.00,26.42 0.00,15.62"/>

    <connection from="ramp" to="down" fromLane="0" toLane="0" via=":merge_0_0" dir="s" state="M"/>
    <connection from="up" to="down" fromLane="0" toLane="1" via=":merge_1_0" dir="s" state="M"/>
    <connection from="up" to="down" fromLane="1" toLane="2" via=":merge_1_1" dir="s" state="M"/>
    <connection from="up" to="down" fromLane="2" toLane="3" via=":merge_1_2" dir="s" state="M"/>

    <connection from=":merge_0" to="down" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":merge_1" to="down" fromLane="0" toLane="1" dir="s" state="M"/>
    <connection from=":merge_1" to="down" fromLane="1" toLane="2" dir="s" state="M"/>
    <connection from=":merge_1" to="down" fromLane="2" toLane="3" dir="s" state="M"/>

</net>
