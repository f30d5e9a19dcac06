<?xml version="1.0" encoding="UTF-8"?>
<!-- offramp: a 3-lane mainline (30 m/s); at "diverge" a one-lane off-ramp leaves its rightmost lane.
     Exiting cars enter in the leftmost lane, 600 m before: they need two lane changes. -->
<nodes>
    <node id="start" x="0.00" y="0.00" type="priority"/>
    <node id="diverge" x="600.00" y="0.00" type="priority"/>
    <node id="end" x="900.00" y="0.00" type="priority"/>
    <node id="exit_end" x="792.84" y="-79.19" type="priority"/>
</nodes>
