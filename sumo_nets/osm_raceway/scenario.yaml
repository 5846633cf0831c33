description: 'A race-track-like loop imported from OSM-style data (own work, CC0 1.0): highway=raceway
  ways, which SUMO''s type map opens only to vip, kept with --keep-types and opened to passenger cars
  by osm_raceway.typ.xml; 1.46 km with 15 m hairpins, points about 40 m apart on straights, curvature-limited
  speed.'
network: osm_raceway.net.xml
sources:
  osm: osm_raceway.osm
  types: osm_raceway.typ.xml
  netconvert_options:
  - --remove-edges.isolated
  - --junctions.join
  - --tls.guess-signals
  - --tls.discard-simple
  - --tls.join
  - --output.street-names
  - --keep-edges.by-type
  - highway.raceway
traffic: []
ego:
  route:
  - '101'
  - '102'
  - '103'
  start_lane: 0
  start_position: 0.0
end:
  route_end: true
speed_profile:
  type: curvature_limited
  max_lateral_acceleration: 3.0
  min_speed: 5.0
  max_speed: 30.0
