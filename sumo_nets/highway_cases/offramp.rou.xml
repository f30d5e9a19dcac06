<?xml version="1.0" encoding="UTF-8"?>
<routes>
    <vType id="car" vClass="passenger" length="4.5" width="1.8" minGap="2.5" accel="2.6" decel="4.5" sigma="0.5" tau="1.2" speedFactor="normc(1.0,0.1,0.8,1.2)"/>
    <vType id="truck" vClass="truck" length="12.0" width="2.5" minGap="3.0" accel="1.2" decel="4.0" sigma="0.5" tau="1.5" maxSpeed="25.0"/>
    <route id="through" edges="up decel down"/>
    <route id="exit" edges="up decel exit"/>
    <flow id="through" type="car" route="through" begin="0" end="240" vehsPerHour="1800" departLane="random" departSpeed="max"/>
    <flow id="through_t" type="truck" route="through" begin="0" end="240" vehsPerHour="100" departLane="0" departSpeed="max"/>
    <flow id="exit_left" type="car" route="exit" begin="0" end="240" vehsPerHour="300" departLane="2" departSpeed="max"/>
    <flow id="exit_right" type="car" route="exit" begin="0" end="240" vehsPerHour="150" departLane="0" departSpeed="max"/>
</routes>
