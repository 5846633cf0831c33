description: 'A sparse OSM-style two-lane motorway (own work, CC0 1.0): nodes about 50 m apart, bends
  of R 1000 m and 800 m, an entry ramp and a footpath the import drops; driven at 15 m/s in the right
  lane for 60 s. No traffic (tests/data/osm_motorway_cut_in.rou.xml adds a cut-in).'
network: osm_motorway.net.xml
sources:
  osm: osm_motorway.osm
  netconvert_options:
  - --remove-edges.isolated
  - --junctions.join
  - --tls.guess-signals
  - --tls.discard-simple
  - --tls.join
  - --output.street-names
  - --keep-edges.by-vclass
  - passenger
traffic: []
ego:
  route:
  - 101#0
  - 101#1
  - '102'
  start_lane: 0
  start_position: 20.0
end:
  route_end: true
  duration: 60.0
speed_profile:
  type: constant
  speed: 15.0
