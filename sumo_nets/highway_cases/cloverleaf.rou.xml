<?xml version="1.0" encoding="UTF-8"?>
<routes>
    <vType id="car" vClass="passenger" length="4.5" width="1.8" minGap="2.5" accel="2.6" decel="4.5" sigma="0.5" tau="1.2" speedFactor="normc(1.0,0.1,0.8,1.2)"/>
    <vType id="truck" vClass="truck" length="12.0" width="2.5" minGap="3.0" accel="1.2" decel="4.0" sigma="0.5" tau="1.5" maxSpeed="25.0"/>
    <route id="through" edges="main_in main_out"/>
    <route id="loop" edges="main_in loop cross"/>
    <flow id="through" type="car" route="through" begin="0" end="240" vehsPerHour="1200" departLane="random" departSpeed="max"/>
    <flow id="loop" type="car" route="loop" begin="0" end="240" vehsPerHour="400" departLane="random" departSpeed="max"/>
</routes>
