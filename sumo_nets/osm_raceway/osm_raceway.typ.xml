<?xml version="1.0" encoding="UTF-8"?>
<!-- SUMO's highway.raceway type (data/typemap/osmNetconvert.typ.xml allows only vip) opened
     to passenger cars, so that the ego may drive the track. -->
<types>
    <type id="highway.raceway" numLanes="2" speed="83.33" priority="15" oneway="false" allow="vip passenger"/>
</types>
