<?xml version="1.0" encoding="UTF-8"?>
<!-- The system under test of the US-101 sweep example (configs/sweeps/us101-share-demand.toml):
     an automated car on SUMO's Krauss model without driver imperfection and with a short
     headway, entering the mainline every 15 s among the demo period's drivers. -->
<routes>
    <vType id="ego" vClass="passenger" length="4.60" width="1.80" minGap="1.5" accel="2.0" decel="4.5" sigma="0.0" tau="0.8" maxSpeed="40" color="1,0,0"/>
    <flow id="ego" type="ego" begin="5" end="125" period="15" departLane="best" departSpeed="avg">
        <route edges="main_in weave main_out"/>
    </flow>
</routes>
