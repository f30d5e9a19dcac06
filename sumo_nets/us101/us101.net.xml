<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-13 09:04:49 by Eclipse SUMO netconvert Version 1.15.0
<configuration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="us101.nod.xml"/>
        <edge-files value="us101.edg.xml"/>
        <connection-files value="us101.con.xml"/>
    </input>

    <output>
        <output-file value="us101.net.xml"/>
    </output>

    <processing>
        <geometry.remove value="false"/>
        <geometry.min-radius.fix value="false"/>
        <offset.disable-normalization value="true"/>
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

    <location netOffset="0.00,0.00" convBoundary="12.61,25.98,577.34,529.88" origBoundary="8.22,21.17,577.34,529.88" projParameter="!"/>

    <edge id=":diverge_0" function="internal">
        <lane id=":diverge_0_0" index="0" speed="24.53" length="3.03" width="3.76" shape="326.89,219.86 329.14,217.83"/>
    </edge>
    <edge id=":diverge_1" function="internal">
        <lane id=":diverge_1_0" index="0" speed="29.06" length="3.00" width="3.63" shape="329.52,222.84 331.79,220.86"/>
        <lane id=":diverge_1_1" index="1" speed="29.06" length="3.00" width="3.42" shape="331.83,225.47 334.10,223.49"/>
        <lane id=":diverge_1_2" index="2" speed="29.06" length="3.00" width="3.34" shape="333.97,227.89 336.22,225.91"/>
        <lane id=":diverge_1_3" index="3" speed="29.06" length="3.00" width="3.51" shape="336.18,230.40 338.42,228.41"/>
        <lane id=":diverge_1_4" index="4" speed="29.06" length="3.00" width="3.67" shape="338.70,233.26 340.95,231.29"/>
    </edge>
    <edge id=":merge_0" function="internal">
        <lane id=":merge_0_0" index="0" speed="24.53" length="3.06" width="3.76" shape="141.05,382.50 143.40,380.54"/>
    </edge>
    <edge id=":merge_1" function="internal">
        <lane id=":merge_1_0" index="0" speed="29.06" length="3.02" width="3.63" shape="143.74,385.51 146.00,383.49"/>
        <lane id=":merge_1_1" index="1" speed="29.06" length="3.02" width="3.42" shape="146.12,388.21 148.39,386.20"/>
        <lane id=":merge_1_2" index="2" speed="29.06" length="3.02" width="3.34" shape="148.32,390.70 150.57,388.68"/>
        <lane id=":merge_1_3" index="3" speed="29.06" length="3.02" width="3.51" shape="150.48,393.15 152.73,391.14"/>
        <lane id=":merge_1_4" index="4" speed="29.06" length="3.02" width="3.67" shape="152.94,395.93 155.19,393.93"/>
    </edge>

    <edge id="main_in" from="start" to="merge" priority="3">
        <lane id="main_in_0" index="0" speed="29.06" length="194.60" width="3.63" customShape="1" shape="7.57,525.63 15.82,515.35 24.73,504.99 47.97,478.81 55.28,471.03 58.35,467.65 66.70,458.84 76.29,449.03 88.14,437.25 100.25,425.65 106.93,419.41 111.32,415.19 121.36,405.87 143.74,385.51"/>
        <lane id="main_in_1" index="1" speed="29.06" length="194.60" width="3.42" customShape="1" shape="9.89,527.59 28.73,505.74 49.95,481.75 56.17,475.16 60.29,470.57 78.25,452.01 91.18,439.11 113.23,418.21 124.41,407.87 140.18,393.48 146.12,388.21"/>
        <lane id="main_in_2" index="2" speed="29.06" length="194.60" width="3.34" customShape="1" shape="12.47,529.77 31.73,507.39 45.83,491.38 50.95,485.69 65.37,470.13 72.84,462.51 75.98,459.19 83.50,451.62 86.61,448.27 91.99,442.99 115.22,420.98 133.15,404.46 148.32,390.70"/>
        <lane id="main_in_3" index="3" speed="29.06" length="194.60" width="3.51" customShape="1" shape="15.25,532.11 27.52,517.32 48.64,493.33 57.91,483.17 68.19,472.06 74.54,465.48 77.71,462.07 85.15,454.57 88.38,451.14 98.14,441.77 118.04,422.92 140.44,402.26 150.48,393.15"/>
        <lane id="main_in_4" index="4" speed="29.06" length="194.60" width="3.67" customShape="1" shape="17.92,534.36 30.58,519.36 43.58,504.42 54.73,491.93 78.82,466.51 89.40,455.60 114.22,430.98 142.41,405.35 152.94,395.93"/>
    </edge>
    <edge id="main_out" from="diverge" to="end" priority="3">
        <lane id="main_out_0" index="0" speed="29.06" length="313.39" width="3.63" customShape="1" shape="331.79,220.86 361.07,195.28 381.65,177.12 413.78,149.08 426.46,138.11 458.57,110.00 470.08,100.05 481.76,90.26 497.02,77.62 504.13,72.06 515.12,63.85 527.21,54.59 549.16,38.14 573.42,20.57"/>
        <lane id="main_out_1" index="1" speed="29.06" length="313.39" width="3.42" customShape="1" shape="334.10,223.49 362.53,198.70 373.98,188.61 386.65,177.69 407.25,159.53 427.98,141.57 461.16,112.39 473.80,101.42 493.85,85.04 508.03,73.62 517.79,66.31 528.68,57.91 548.07,43.16 575.35,23.25"/>
        <lane id="main_out_2" index="2" speed="29.06" length="313.39" width="3.34" customShape="1" shape="336.22,225.91 340.26,222.34 350.69,213.44 362.12,203.36 375.91,191.34 388.68,180.46 409.18,162.22 418.40,154.32 451.62,125.12 475.74,104.21 485.09,96.39 493.47,89.78 510.12,76.43 516.08,71.79 549.97,45.90 577.26,25.88"/>
        <lane id="main_out_3" index="3" speed="29.06" length="313.39" width="3.51" customShape="1" shape="338.42,228.41 341.94,225.27 353.54,215.39 364.89,205.27 386.82,186.37 408.59,167.22 421.31,156.30 429.34,149.27 440.65,139.10 452.25,129.20 463.65,119.13 485.64,100.27 518.98,73.81 531.05,64.51 543.30,55.42 555.33,46.12 579.30,28.70"/>
        <lane id="main_out_4" index="4" speed="29.06" length="313.39" width="3.67" customShape="1" shape="340.95,231.29 354.38,219.61 365.83,209.49 387.67,190.53 409.44,171.42 432.55,151.48 443.83,141.39 454.28,132.50 465.68,122.33 476.06,113.36 488.90,102.74 522.17,76.01 531.70,68.45 546.41,57.57 557.23,49.26 581.31,31.47"/>
    </edge>
    <edge id="off_ramp" from="diverge" to="ramp_end" priority="1">
        <lane id="off_ramp_0" index="0" speed="20.00" length="111.14" width="3.76" customShape="1" shape="329.14,217.83 337.09,210.56 345.83,202.06 349.10,198.83 367.23,180.32 392.48,153.78 402.89,142.66 406.70,138.28"/>
    </edge>
    <edge id="on_ramp" from="ramp_start" to="merge" priority="1">
        <lane id="on_ramp_0" index="0" speed="20.00" length="83.79" width="3.76" customShape="1" shape="74.32,432.81 78.03,431.18 80.75,429.81 82.26,428.88 86.17,426.33 93.61,420.89 102.08,414.40 108.03,409.65 121.06,399.05 141.05,382.50"/>
    </edge>
    <edge id="weave" from="merge" to="diverge" priority="3">
        <lane id="weave_0" index="0" speed="29.06" length="243.90" width="3.76" acceleration="1" customShape="1" shape="143.40,380.54 149.20,375.63 158.42,367.60 268.55,271.28 286.78,255.13 302.97,241.16 317.81,228.04 326.89,219.86"/>
        <lane id="weave_1" index="1" speed="29.06" length="243.90" width="3.63" customShape="1" shape="146.00,383.49 178.66,354.79 210.82,326.74 254.37,288.56 262.47,281.62 283.05,263.48 329.52,222.84"/>
        <lane id="weave_2" index="2" speed="29.06" length="243.90" width="3.42" customShape="1" shape="148.39,386.20 164.09,372.24 181.25,357.16 208.81,333.14 236.28,308.98 256.98,290.95 265.09,284.03 284.46,266.81 297.19,255.92 317.70,237.71 331.83,225.47"/>
        <lane id="weave_3" index="3" speed="29.06" length="243.90" width="3.34" customShape="1" shape="150.57,388.68 166.02,374.97 194.63,349.84 206.20,339.90 218.76,328.76 229.10,319.79 250.79,300.62 265.82,287.71 272.73,281.68 287.51,268.56 299.08,258.56 307.05,251.46 333.97,227.89"/>
        <lane id="weave_4" index="4" speed="29.06" length="243.90" width="3.51" customShape="1" shape="152.73,391.14 184.90,362.87 196.44,352.88 207.80,342.81 239.99,314.71 253.65,302.62 285.89,274.62 297.24,264.44 329.42,236.42 336.18,230.40"/>
        <lane id="weave_5" index="5" speed="29.06" length="243.90" width="3.67" customShape="1" shape="155.19,393.93 187.96,364.99 198.36,356.06 210.85,344.84 231.46,326.69 243.01,316.77 276.28,287.67 287.79,277.73 298.10,268.62 310.76,257.62 320.97,248.57 332.60,238.63 338.70,233.26"/>
    </edge>

    <junction id="diverge" type="priority" x="334.00" y="225.60" incLanes="weave_0 weave_1 weave_2 weave_3 weave_4 weave_5" intLanes=":diverge_0_0 :diverge_1_0 :diverge_1_1 :diverge_1_2 :diverge_1_3 :diverge_1_4" shape="342.16,232.67 330.59,219.50 330.40,219.21 327.87,216.44 325.65,218.45 339.91,234.63">
        <request index="0" response="000000" foes="000000" cont="0"/>
        <request index="1" response="000000" foes="000000" cont="0"/>
        <request index="2" response="000000" foes="000000" cont="0"/>
        <request index="3" response="000000" foes="000000" cont="0"/>
        <request index="4" response="000000" foes="000000" cont="0"/>
        <request index="5" response="000000" foes="000000" cont="0"/>
    </junction>
    <junction id="end" type="dead_end" x="577.34" y="25.98" incLanes="main_out_0 main_out_1 main_out_2 main_out_3 main_out_4" intLanes="" shape="572.35,19.10 582.39,32.95"/>
    <junction id="merge" type="priority" x="148.26" y="388.31" incLanes="on_ramp_0 main_in_0 main_in_1 main_in_2 main_in_3 main_in_4" intLanes=":merge_0_0 :merge_1_0 :merge_1_1 :merge_1_2 :merge_1_3 :merge_1_4" shape="156.41,395.31 142.16,379.13 139.86,381.05 142.25,383.95 142.54,384.15 154.16,397.31">
        <request index="0" response="000000" foes="000000" cont="0"/>
        <request index="1" response="000000" foes="000000" cont="0"/>
        <request index="2" response="000000" foes="000000" cont="0"/>
        <request index="3" response="000000" foes="000000" cont="0"/>
        <request index="4" response="000000" foes="000000" cont="0"/>
        <request index="5" response="000000" foes="000000" cont="0"/>
    </junction>
    <junction id="ramp_end" type="dead_end" x="406.70" y="138.28" incLanes="off_ramp_0" intLanes="" shape="405.28,137.05 408.12,139.51"/>
    <junction id="ramp_start" type="dead_end" x="74.33" y="432.83" incLanes="" intLanes="" shape="75.08,434.53 73.57,431.09"/>
    <junction id="start" type="dead_end" x="12.61" y="529.88" incLanes="" intLanes="" shape="19.32,535.55 6.18,524.46"/>

    <connection from="main_in" to="weave" fromLane="0" toLane="1" via=":merge_1_0" dir="s" state="M"/>
    <connection from="main_in" to="weave" fromLane="1" toLane="2" via=":merge_1_1" dir="s" state="M"/>
    <connection from="main_in" to="weave" fromLane="2" toLane="3" via=":merge_1_2" dir="s" state="M"/>
    <connection from="main_in" to="weave" fromLane="3" toLane="4" via=":merge_1_3" dir="s" state="M"/>
    <connection from="main_in" to="weave" fromLane="4" toLane="5" via=":merge_1_4" dir="s" state="M"/>
    <connection from="on_ramp" to="weave" fromLane="0" toLane="0" via=":merge_0_0" dir="s" state="M"/>
    <connection from="weave" to="off_ramp" fromLane="0" toLane="0" via=":diverge_0_0" dir="R" state="M"/>
    <connection from="weave" to="main_out" fromLane="1" toLane="0" via=":diverge_1_0" dir="s" state="M"/>
    <connection from="weave" to="main_out" fromLane="2" toLane="1" via=":diverge_1_1" dir="s" state="M"/>
    <connection from="weave" to="main_out" fromLane="3" toLane="2" via=":diverge_1_2" dir="s" state="M"/>
    <connection from="weave" to="main_out" fromLane="4" toLane="3" via=":diverge_1_3" dir="s" state="M"/>
    <connection from="weave" to="main_out" fromLane="5" toLane="4" via=":diverge_1_4" dir="s" state="M"/>

    <connection from=":diverge_0" to="off_ramp" fromLane="0" toLane="0" dir="R" state="M"/>
    <connection from=":diverge_1" to="main_out" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":diverge_1" to="main_out" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":diverge_1" to="main_out" fromLane="2" toLane="2" dir="s" state="M"/>
    <connection from=":diverge_1" to="main_out" fromLane="3" toLane="3" dir="s" state="M"/>
    <connection from=":diverge_1" to="main_out" fromLane="4" toLane="4" dir="s" state="M"/>
    <connection from=":merge_0" to="weave" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":merge_1" to="weave" fromLane="0" toLane="1" dir="s" state="M"/>
    <connection from=":merge_1" to="weave" fromLane="1" toLane="2" dir="s" state="M"/>
    <connection from=":merge_1" to="weave" fromLane="2" toLane="3" dir="s" state="M"/>
    <connection from=":merge_1" to="weave" fromLane="3" toLane="4" dir="s" state="M"/>
    <connection from=":merge_1" to="weave" fromLane="4" toLane="5" dir="s" state="M"/>

</net>
