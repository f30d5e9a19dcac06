<?xml version="1.0" encoding="UTF-8"?>
<!-- Demand through the grid: straight runs and turns at the traffic lights. -->
<routes>
    <vType id="car" vClass="passenger" length="4.5" width="1.8" minGap="2.5" accel="2.6" decel="4.5" sigma="0.5" tau="1.2" speedFactor="normc(1.0,0.1,0.8,1.2)"/>
    <route id="we" edges="A1B1 B1C1"/>
    <route id="ew" edges="C1B1 B1A1"/>
    <route id="sn" edges="B0B1 B1B2"/>
    <route id="turn_left" edges="A0B0 B0B1 B1A1"/>
    <route id="turn_right" edges="A2B2 B2B1 B1C1"/>
    <flow id="we" type="car" route="we" begin="0" end="200" vehsPerHour="400" departLane="random" departSpeed="max"/>
    <flow id="ew" type="car" route="ew" begin="0" end="200" vehsPerHour="400" departLane="random" departSpeed="max"/>
    <flow id="sn" type="car" route="sn" begin="0" end="200" vehsPerHour="300" departLane="random" departSpeed="max"/>
    <flow id="turn_left" type="car" route="turn_left" begin="0" end="200" vehsPerHour="200" departLane="random" departSpeed="max"/>
    <flow id="turn_right" type="car" route="turn_right" begin="0" end="200" vehsPerHour="200" departLane="random" departSpeed="max"/>
</routes>
