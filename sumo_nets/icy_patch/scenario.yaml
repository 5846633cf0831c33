description: >
  A 90 degree left curve of radius 200 m driven at 15 m/s (1.1 m/s^2) with an icy patch
  (mu 0.2) over 150 m in the middle of the curve and a wet exit road (mu 0.6).
network: icy_patch.net.xml
sources:
  nodes: icy_patch.nod.xml
  edges: icy_patch.edg.xml
traffic: [icy_patch.rou.xml]
ego:
  route: [approach, approach.1, approach.2, approach.3, approach.4, approach.5, exit]
  start_lane: 0
  start_position: 10.0
end:
  route_end: true
speed_profile: {type: constant, speed: 15.0}
friction:
  default: 1.0
  zones:
    - {from: 230.0, to: 380.0, mu: 0.2}
    - {edge: exit, mu: 0.6}
