description: >
  Replica of the high-speed test of Tagne et al. (2015): one counter-clockwise lap of a
  1.66 km circuit with clothoid transitions (curvature between -0.02 and +0.02 1/m). From a
  start at 5 m/s the car reaches 24 m/s and takes the large left turn (R 160 m, 137 degrees,
  0.37 g) around t = 23 s, brakes for an R 50 m hairpin at 11 m/s, reaches 28 m/s on the back
  straight, takes an R 50 m right bend and two left turns (R 100 m) at 17-18 m/s. No traffic.
network: paper_circuit.net.xml
sources:
  nodes: paper_circuit.nod.xml
  edges: paper_circuit.edg.xml
traffic: [paper_circuit.rou.xml]
ego:
  route: [c1, c1.1, c1.2, c1.3, c1.4, c1.5, c1.6, c1.7, c1.8, c1.9, c2, c2.1, c3, c3.1, c3.2, c3.3, c4, c4.1, c4.2, c4.3, c4.4]
  start_lane: 0
  start_position: 5.0
end:
  route_end: true
speed_profile:
  type: distance
  max_acceleration: 2.5
  max_deceleration: 3.0
  points: [[0.0, 5.0], [130.0, 24.0], [658.9, 24.0], [758.9, 11.0], [853.7, 11.0], [873.7, 30.0],
           [1081.9, 30.0], [1091.9, 11.0], [1138.1, 11.0], [1168.1, 17.0], [1291.2, 17.0],
           [1321.2, 18.0], [1578.1, 18.0], [1658.0, 25.0]]
