<!-- Two lanes whose shapes overlap by 0.6 m at their joint (the second starts behind the end of the first), written by hand for tests/test_sumo_route.py. -->
<net version="1.20" junctionCornerDetail="5" limitTurnSpeed="5.50">
    <location netOffset="0.00,0.00" convBoundary="0.00,0.00,200.00,0.05" origBoundary="0.00,0.00,200.00,0.05" projParameter="!"/>
    <edge id="A" from="n0" to="J" priority="1">
        <lane id="A_0" index="0" speed="20.00" length="100.00" shape="0.00,0.00 100.00,0.00"/>
    </edge>
    <edge id="B" from="J" to="n2" priority="1">
        <lane id="B_0" index="0" speed="20.00" length="100.60" shape="99.40,0.05 200.00,0.05"/>
    </edge>
    <junction id="n0" type="dead_end" x="0.00" y="0.00" incLanes="" intLanes="" shape="0.00,1.75 0.00,-1.75"/>
    <junction id="J" type="priority" x="100.00" y="0.00" incLanes="A_0" intLanes="" shape="100.00,1.75 100.00,-1.75">
        <request index="0" response="0" foes="0" cont="0"/>
    </junction>
    <junction id="n2" type="dead_end" x="200.00" y="0.05" incLanes="B_0" intLanes="" shape="200.00,1.80 200.00,-1.70"/>
    <connection from="A" to="B" fromLane="0" toLane="0" dir="s" state="M"/>
</net>
