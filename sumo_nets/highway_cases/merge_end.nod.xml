<?xml version="1.0" encoding="UTF-8"?>
<!-- merge_end: a 2-lane mainline (27 m/s); at "merge" an on-ramp joins as a third, rightmost lane
     (an acceleration lane) that ends at "drop", 250 m later: ramp cars must merge left before it. -->
<nodes>
    <node id="start" x="0.00" y="0.00" type="priority"/>
    <node id="merge" x="300.00" y="0.00" type="priority"/>
    <node id="drop" x="550.00" y="0.00" type="priority"/>
    <node id="end" x="850.00" y="0.00" type="priority"/>
    <node id="ramp_start" x="150.00" y="-49.19" type="priority"/>
</nodes>
