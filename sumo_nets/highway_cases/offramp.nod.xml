<?xml version="1.0" encoding="UTF-8"?>
<!-- offramp: a 3-lane mainline (30 m/s). At "taper" a deceleration lane opens on the right; 250 m
     later, at "diverge", the one-lane off-ramp leaves from it. Exiting cars enter in the leftmost
     lane, 750 m before the ramp: they need three lane changes (two on the mainline, one into the
     deceleration lane). The ramp leaves the deceleration lane, not a through lane, so at the gore
     an exiting car is a lane width from the through traffic, as on a real motorway. -->
<nodes>
    <node id="start" x="0.00" y="0.00" type="priority"/>
    <node id="taper" x="500.00" y="0.00" type="priority"/>
    <node id="diverge" x="750.00" y="0.00" type="priority"/>
    <node id="end" x="1050.00" y="0.00" type="priority"/>
    <node id="exit_end" x="942.84" y="-82.79" type="priority"/>
</nodes>
