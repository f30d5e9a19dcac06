<?xml version="1.0" encoding="UTF-8"?>
<!-- Synthetic highway: 3-lane mainline; an on-ramp adds a fourth lane at "merge"; the
     downstream edge bends left on a 500 m radius. Shapes were sampled every 5-10 m. -->
<nodes>
    <node id="start" x="0.00" y="0.00" type="priority"/>
    <node id="merge" x="150.00" y="0.00" type="priority"/>
    <node id="end" x="395.46" y="35.67" type="priority"/>
    <node id="ramp" x="29.36" y="-26.42" type="priority"/>
</nodes>
