<routes>
    <!-- Three cars ahead of the ego; SUMO's own cars ignore the friction zones. -->
    <vType id="car" vClass="passenger" length="4.5" minGap="2.5" accel="2.6" decel="4.5" sigma="0.5" speedFactor="0.9" speedDev="0.1"/>
    <route id="road" edges="approach approach.1 approach.2 approach.3 approach.4 approach.5 exit"/>
    <route id="from_approach.1" edges="approach.1 approach.2 approach.3 approach.4 approach.5 exit"/>
    <vehicle id="ahead_1" type="car" depart="0.00" departPos="80.0" departSpeed="desired" route="road"/>
    <vehicle id="ahead_2" type="car" depart="0.00" departPos="160.0" departSpeed="desired" route="road"/>
    <vehicle id="ahead_3" type="car" depart="0.00" departPos="40.5" departSpeed="desired" route="from_approach.1"/>
</routes>
