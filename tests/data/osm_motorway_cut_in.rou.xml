<routes>
    <!-- For sumo_nets/osm_motorway with the ego at 25 m/s from 20 m: a truck at 15 m/s in the
         left lane, inserted at 4 s with its rear 40 m ahead of the ego's front bumper, moves right
         into the ego's lane (keep-right) at once: a cut-in closing at 10 m/s. -->
    <vType id="truck" vClass="truck" length="12" width="2.5" maxSpeed="15" accel="1.0" decel="4.0" sigma="0"
           speedDev="0" lcKeepRight="100"/>
    <vehicle id="truck" type="truck" depart="4" departLane="1" departPos="175" departSpeed="15">
        <route edges="101#0 101#1 102"/>
    </vehicle>
</routes>
