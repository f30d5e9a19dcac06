<?xml version="1.0" encoding="UTF-8"?>
<!-- The oval's experts (issue 16): 78 cars, 20 aggressive, 20 passive, 19 speeder, 19 tailgater, spread over the three lanes of the whole
     track (about one every 110 m a lane), each route one lap (a route that holds an edge twice makes SUMO 1.15 abort once a moved car
     enters it again; `sumo-gail styles demos` keeps every route one lap ahead as cars drive on,
     `sumo-gail run` drives them on past their route's end, SUMO's route following them).
     The styled policy drives them by their ids' styles (control::styles). -->
<routes>
    <vType id="car" vClass="passenger" length="4.50" width="1.80" minGap="2.0" maxSpeed="40"/>
    <route id="from_south" edges="south east north west"/>
    <route id="from_east" edges="east north west south"/>
    <route id="from_north" edges="north west south east"/>
    <route id="from_west" edges="west south east north"/>
    <vehicle id="speeder.0" type="car" route="from_south" depart="0" departLane="0" departPos="49.95" departSpeed="20"/>
    <vehicle id="tailgater.0" type="car" route="from_south" depart="0" departLane="0" departPos="149.84" departSpeed="20"/>
    <vehicle id="passive.0" type="car" route="from_south" depart="0" departLane="0" departPos="249.73" departSpeed="20"/>
    <vehicle id="passive.1" type="car" route="from_south" depart="0" departLane="0" departPos="349.62" departSpeed="20"/>
    <vehicle id="aggressive.0" type="car" route="from_south" depart="0" departLane="1" departPos="60.95" departSpeed="20"/>
    <vehicle id="speeder.1" type="car" route="from_south" depart="0" departLane="1" departPos="160.84" departSpeed="20"/>
    <vehicle id="tailgater.1" type="car" route="from_south" depart="0" departLane="1" departPos="260.73" departSpeed="20"/>
    <vehicle id="tailgater.2" type="car" route="from_south" depart="0" departLane="1" departPos="360.62" departSpeed="20"/>
    <vehicle id="speeder.2" type="car" route="from_south" depart="0" departLane="2" departPos="71.95" departSpeed="20"/>
    <vehicle id="aggressive.1" type="car" route="from_south" depart="0" departLane="2" departPos="171.84" departSpeed="20"/>
    <vehicle id="aggressive.2" type="car" route="from_south" depart="0" departLane="2" departPos="271.73" departSpeed="20"/>
    <vehicle id="aggressive.3" type="car" route="from_south" depart="0" departLane="2" departPos="371.62" departSpeed="20"/>
    <vehicle id="passive.2" type="car" route="from_east" depart="0" departLane="0" departPos="52.32" departSpeed="20"/>
    <vehicle id="speeder.3" type="car" route="from_east" depart="0" departLane="0" departPos="156.96" departSpeed="20"/>
    <vehicle id="tailgater.3" type="car" route="from_east" depart="0" departLane="0" departPos="261.60" departSpeed="20"/>
    <vehicle id="aggressive.4" type="car" route="from_east" depart="0" departLane="0" departPos="366.24" departSpeed="20"/>
    <vehicle id="aggressive.5" type="car" route="from_east" depart="0" departLane="0" departPos="470.88" departSpeed="20"/>
    <vehicle id="tailgater.4" type="car" route="from_east" depart="0" departLane="0" departPos="575.51" departSpeed="20"/>
    <vehicle id="tailgater.5" type="car" route="from_east" depart="0" departLane="0" departPos="680.15" departSpeed="20"/>
    <vehicle id="tailgater.6" type="car" route="from_east" depart="0" departLane="0" departPos="784.79" departSpeed="20"/>
    <vehicle id="tailgater.7" type="car" route="from_east" depart="0" departLane="0" departPos="889.43" departSpeed="20"/>
    <vehicle id="speeder.4" type="car" route="from_east" depart="0" departLane="1" departPos="63.32" departSpeed="20"/>
    <vehicle id="speeder.5" type="car" route="from_east" depart="0" departLane="1" departPos="167.96" departSpeed="20"/>
    <vehicle id="tailgater.8" type="car" route="from_east" depart="0" departLane="1" departPos="272.60" departSpeed="20"/>
    <vehicle id="passive.3" type="car" route="from_east" depart="0" departLane="1" departPos="377.24" departSpeed="20"/>
    <vehicle id="aggressive.6" type="car" route="from_east" depart="0" departLane="1" departPos="481.88" departSpeed="20"/>
    <vehicle id="passive.4" type="car" route="from_east" depart="0" departLane="1" departPos="586.51" departSpeed="20"/>
    <vehicle id="passive.5" type="car" route="from_east" depart="0" departLane="1" departPos="691.15" departSpeed="20"/>
    <vehicle id="speeder.6" type="car" route="from_east" depart="0" departLane="1" departPos="795.79" departSpeed="20"/>
    <vehicle id="aggressive.7" type="car" route="from_east" depart="0" departLane="1" departPos="900.43" departSpeed="20"/>
    <vehicle id="speeder.7" type="car" route="from_east" depart="0" departLane="2" departPos="74.32" departSpeed="20"/>
    <vehicle id="tailgater.9" type="car" route="from_east" depart="0" departLane="2" departPos="178.96" departSpeed="20"/>
    <vehicle id="tailgater.10" type="car" route="from_east" depart="0" departLane="2" departPos="283.60" departSpeed="20"/>
    <vehicle id="speeder.8" type="car" route="from_east" depart="0" departLane="2" departPos="388.24" departSpeed="20"/>
    <vehicle id="passive.6" type="car" route="from_east" depart="0" departLane="2" departPos="492.88" departSpeed="20"/>
    <vehicle id="speeder.9" type="car" route="from_east" depart="0" departLane="2" departPos="597.51" departSpeed="20"/>
    <vehicle id="tailgater.11" type="car" route="from_east" depart="0" departLane="2" departPos="702.15" departSpeed="20"/>
    <vehicle id="tailgater.12" type="car" route="from_east" depart="0" departLane="2" departPos="806.79" departSpeed="20"/>
    <vehicle id="aggressive.8" type="car" route="from_east" depart="0" departLane="2" departPos="911.43" departSpeed="20"/>
    <vehicle id="passive.7" type="car" route="from_north" depart="0" departLane="0" departPos="49.95" departSpeed="20"/>
    <vehicle id="speeder.10" type="car" route="from_north" depart="0" departLane="0" departPos="149.84" departSpeed="20"/>
    <vehicle id="passive.8" type="car" route="from_north" depart="0" departLane="0" departPos="249.73" departSpeed="20"/>
    <vehicle id="aggressive.9" type="car" route="from_north" depart="0" departLane="0" departPos="349.62" departSpeed="20"/>
    <vehicle id="aggressive.10" type="car" route="from_north" depart="0" departLane="1" departPos="60.95" departSpeed="20"/>
    <vehicle id="aggressive.11" type="car" route="from_north" depart="0" departLane="1" departPos="160.84" departSpeed="20"/>
    <vehicle id="speeder.11" type="car" route="from_north" depart="0" departLane="1" departPos="260.73" departSpeed="20"/>
    <vehicle id="aggressive.12" type="car" route="from_north" depart="0" departLane="1" departPos="360.62" departSpeed="20"/>
    <vehicle id="aggressive.13" type="car" route="from_north" depart="0" departLane="2" departPos="71.95" departSpeed="20"/>
    <vehicle id="speeder.12" type="car" route="from_north" depart="0" departLane="2" departPos="171.84" departSpeed="20"/>
    <vehicle id="tailgater.13" type="car" route="from_north" depart="0" departLane="2" departPos="271.73" departSpeed="20"/>
    <vehicle id="tailgater.14" type="car" route="from_north" depart="0" departLane="2" departPos="371.62" departSpeed="20"/>
    <vehicle id="aggressive.14" type="car" route="from_west" depart="0" departLane="0" departPos="52.32" departSpeed="20"/>
    <vehicle id="tailgater.15" type="car" route="from_west" depart="0" departLane="0" departPos="156.96" departSpeed="20"/>
    <vehicle id="speeder.13" type="car" route="from_west" depart="0" departLane="0" departPos="261.60" departSpeed="20"/>
    <vehicle id="speeder.14" type="car" route="from_west" depart="0" departLane="0" departPos="366.24" departSpeed="20"/>
    <vehicle id="passive.9" type="car" route="from_west" depart="0" departLane="0" departPos="470.88" departSpeed="20"/>
    <vehicle id="tailgater.16" type="car" route="from_west" depart="0" departLane="0" departPos="575.51" departSpeed="20"/>
    <vehicle id="tailgater.17" type="car" route="from_west" depart="0" departLane="0" departPos="680.15" departSpeed="20"/>
    <vehicle id="tailgater.18" type="car" route="from_west" depart="0" departLane="0" departPos="784.79" departSpeed="20"/>
    <vehicle id="passive.10" type="car" route="from_west" depart="0" departLane="0" departPos="889.43" departSpeed="20"/>
    <vehicle id="speeder.15" type="car" route="from_west" depart="0" departLane="1" departPos="63.32" departSpeed="20"/>
    <vehicle id="passive.11" type="car" route="from_west" depart="0" departLane="1" departPos="167.96" departSpeed="20"/>
    <vehicle id="passive.12" type="car" route="from_west" depart="0" departLane="1" departPos="272.60" departSpeed="20"/>
    <vehicle id="speeder.16" type="car" route="from_west" depart="0" departLane="1" departPos="377.24" departSpeed="20"/>
    <vehicle id="passive.13" type="car" route="from_west" depart="0" departLane="1" departPos="481.88" departSpeed="20"/>
    <vehicle id="passive.14" type="car" route="from_west" depart="0" departLane="1" departPos="586.51" departSpeed="20"/>
    <vehicle id="aggressive.15" type="car" route="from_west" depart="0" departLane="1" departPos="691.15" departSpeed="20"/>
    <vehicle id="speeder.17" type="car" route="from_west" depart="0" departLane="1" departPos="795.79" departSpeed="20"/>
    <vehicle id="passive.15" type="car" route="from_west" depart="0" departLane="1" departPos="900.43" departSpeed="20"/>
    <vehicle id="aggressive.16" type="car" route="from_west" depart="0" departLane="2" departPos="74.32" departSpeed="20"/>
    <vehicle id="aggressive.17" type="car" route="from_west" depart="0" departLane="2" departPos="178.96" departSpeed="20"/>
    <vehicle id="passive.16" type="car" route="from_west" depart="0" departLane="2" departPos="283.60" departSpeed="20"/>
    <vehicle id="passive.17" type="car" route="from_west" depart="0" departLane="2" departPos="388.24" departSpeed="20"/>
    <vehicle id="passive.18" type="car" route="from_west" depart="0" departLane="2" departPos="492.88" departSpeed="20"/>
    <vehicle id="aggressive.18" type="car" route="from_west" depart="0" departLane="2" departPos="597.51" departSpeed="20"/>
    <vehicle id="passive.19" type="car" route="from_west" depart="0" departLane="2" departPos="702.15" departSpeed="20"/>
    <vehicle id="aggressive.19" type="car" route="from_west" depart="0" departLane="2" departPos="806.79" departSpeed="20"/>
    <vehicle id="speeder.18" type="car" route="from_west" depart="0" departLane="2" departPos="911.43" departSpeed="20"/>
</routes>
