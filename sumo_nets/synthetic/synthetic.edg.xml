<?xml version="1.0" encoding="UTF-8"?>
<!-- Edge lines are the left road border (SUMO's default spreadType "right"). -->
<edges>
    <!-- mainline upstream: 3 lanes, straight, 150 m -->
    <edge id="up" from="start" to="merge" numLanes="3" speed="27.0" width="3.6"/>
    <!-- downstream: 4 lanes (lane 0 comes from the ramp), 60 m straight then a left bend of radius 500 m -->
    <edge id="down" from="merge" to="end" numLanes="4" speed="27.0" width="3.6"
          shape="150.00,0.00 210.00,0.00 215.00,0.02 220.00,0.10 225.00,0.22 229.99,0.40 234.99,0.62 239.98,0.90 244.97,1.22 249.96,1.60 254.94,2.02 259.92,2.50 264.89,3.02 269.86,3.60 274.82,4.22 279.77,4.89 284.72,5.61 289.66,6.39 294.59,7.21 299.51,8.08 304.43,9.00 309.33,9.97 314.23,10.98 319.11,12.05 323.99,13.17 328.85,14.33 333.70,15.54 338.54,16.81 343.37,18.11 348.18,19.47 352.98,20.88 357.76,22.33 362.53,23.83 367.28,25.38 372.02,26.98 376.74,28.62 381.45,30.31 386.14,32.05 390.81,33.84 395.46,35.67"/>
    <!-- on-ramp: one lane, a 120 m arc that ends parallel to the mainline -->
    <edge id="ramp" from="ramp" to="merge" numLanes="1" speed="22.0" width="3.6"
          shape="29.36,-26.42 39.05,-23.94 48.79,-21.67 58.58,-19.61 68.40,-17.76 78.27,-16.13 88.17,-14.72 98.10,-13.52 108.05,-12.54 118.02,-11.78 128.01,-11.24 138.00,-10.91 148.00,-10.80"/>
</edges>
