# Road friction x speed: four road conditions (Kiencke and Nielsen's typical adhesion, the
# paper's Table II) x three constant speeds x the three controllers and PBC-PI with the gains
# of the stability analysis (pbc_pi_margin, controllers/pbc_pi.py MARGIN_GAINS) x three seeds,
# on two scenarios with traffic. 4 x 3 x 4 x 3 x 2 = 288 runs.
name: friction_speed
description: >
  How the three controllers (and PBC-PI with the gains of the stability analysis) degrade with road friction and speed: dry (1.0), wet (0.7), snow
  (0.3) and ice (0.1), known to the controllers, at 15, 22 and 30 m/s, on the three-lane
  highway with dense traffic and on the ISO 3888-2 style double lane change next to a
  traffic lane. The ego keeps a safe gap to its SUMO leader (IDM); sensing as in the paper;
  three seeds of traffic and sensor noise. Leaving the lane or diverging on ice is a finding.
scenarios: [highway_curves, double_lane_change]
controllers:
  - smc
  - ii
  - pbc_pi
  - {name: pbc_pi_margin, controller: pbc_pi, gains: {lam: 0.5, kP: 0.34, kI: 0.34}}
friction:
  table: {dry: 1.0, wet: 0.7, snow: 0.3, ice: 0.1}
  known_to_controller: true
speed_profiles:
  slow: {type: constant, speed: 15.0}
  medium: {type: constant, speed: 22.0}
  fast: {type: constant, speed: 30.0}
sensing: [estimated]
seeds: [0, 1, 2]
traffic_aware: true
