<?xml version="1.0" encoding="UTF-8"?>
<!-- The generator's bottleneck (ngsim_to_sumo generate): 6 m/s on the downstream end of
     the mainline, which keeps the section congested as in the generated data. -->
<additional>
    <variableSpeedSign id="bottleneck" lanes="main_out_0 main_out_1 main_out_2 main_out_3 main_out_4">
        <step time="0" speed="6.0"/>
    </variableSpeedSign>
</additional>
