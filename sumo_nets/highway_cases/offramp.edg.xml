<?xml version="1.0" encoding="UTF-8"?>
<edges>
    <edge id="up" from="start" to="diverge" numLanes="3" speed="30.0" width="3.6"/>
    <edge id="down" from="diverge" to="end" numLanes="3" speed="30.0" width="3.6"/>
    <!-- a 300 m radius arc of 40 degrees to the right around (600, -309), tangent to up's lane 0
         where it starts (a taper); its line is the lane centre -->
    <edge id="exit" from="diverge" to="exit_end" numLanes="1" speed="25.0" width="3.6" spreadType="center"
          shape="600.00,-9.00 610.47,-9.18 620.93,-9.73 631.36,-10.64 641.75,-11.92 652.09,-13.56 662.37,-15.56 672.58,-17.91 682.69,-20.62 692.71,-23.68 702.61,-27.09 712.38,-30.84 722.02,-34.94 731.51,-39.36 740.84,-44.12 750.00,-49.19 758.98,-54.59 767.76,-60.29 776.34,-66.29 784.70,-72.60 792.84,-79.19"/>
</edges>
