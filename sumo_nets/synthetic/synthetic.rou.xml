<?xml version="1.0" encoding="UTF-8"?>
<!-- Free-flow demand for the synthetic highway: about 1800 veh/h on the mainline, 300 veh/h on the ramp. -->
<routes>
    <vType id="car" vClass="passenger" length="4.5" width="1.8" minGap="2.5" accel="2.6" decel="4.5"
           sigma="0.5" tau="1.2" speedFactor="normc(1.0,0.1,0.8,1.2)"/>
    <vType id="truck" vClass="truck" length="12.0" width="2.5" minGap="3.0" accel="1.2" decel="4.0"
           sigma="0.5" tau="1.5" maxSpeed="25.0"/>
    <route id="main" edges="up down"/>
    <route id="onramp" edges="ramp down"/>
    <flow id="main_0" type="car"   route="main"   begin="0" end="3600" vehsPerHour="600" departLane="0" departSpeed="max"/>
    <flow id="main_1" type="car"   route="main"   begin="0" end="3600" vehsPerHour="600" departLane="1" departSpeed="max"/>
    <flow id="main_2" type="car"   route="main"   begin="0" end="3600" vehsPerHour="500" departLane="2" departSpeed="max"/>
    <flow id="main_t" type="truck" route="main"   begin="0" end="3600" vehsPerHour="100" departLane="0" departSpeed="max"/>
    <flow id="ramp"   type="car"   route="onramp" begin="0" end="3600" vehsPerHour="300" departLane="0" departSpeed="max"/>
</routes>
