<?xml version="1.0" encoding="UTF-8"?>
<edges>
    <edge id="up" from="start" to="drop" numLanes="3" speed="30.0" width="3.6"/>
    <edge id="down" from="drop" to="end" numLanes="2" speed="30.0" width="3.6"/>
</edges>
