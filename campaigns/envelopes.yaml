# Operating envelopes: `evaluate envelope campaigns/envelopes.yaml` (183 runs, 56-107 s on 2 busy cores).
# Each controller's friction limit on highway_curves at 15, 22 and 30 m/s: the lowest uniform
# road friction (known to the controller) at which the run ends ok with |lateral error| at most
# 0.5 m, to 0.01, by a coarse scan of 6 values from 0.02 to 1.0 and bisection. The speed is
# held constant (no traffic awareness), and 30 s ends the run before the ego at 30 m/s reaches
# a slower car of its lane (at 32 s): 450 m at 15 m/s (the R 600 m curve), 660 m at 22 m/s
# (5 s into the R 400 m curve) and 900 m at 30 m/s (through it).
name: envelopes
description: >
  Friction limit of the paper's three controllers (PBC-PI also with the gains of the stability
  analysis, pbc_pi_margin) and the Stanley and LQR baselines on the
  three-lane highway in traffic, with the paper's sensing, at three constant speeds: the lowest
  known road friction at which the run ends ok and keeps |lateral error| within 0.5 m.
scenarios: [highway_curves]
controllers:
  - smc
  - ii
  - pbc_pi
  - {name: pbc_pi_margin, controller: pbc_pi, gains: {lam: 0.5, kP: 0.34, kI: 0.34}}   # controllers/pbc_pi.py MARGIN_GAINS
  - stanley
  - lqr
speed_profiles:
  v15: {type: constant, speed: 15.0}
  v22: {type: constant, speed: 22.0}
  v30: {type: constant, speed: 30.0}
sensing: [estimated]
seeds: [0]
duration: 30.0
search: {axis: mu, low: 0.02, high: 1.0, tolerance: 0.01}
pass: {max_abs_lateral_error: 0.5}
