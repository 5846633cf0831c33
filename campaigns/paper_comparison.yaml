# Tagne, Talj, Charara (IEEE T-ITS 2015), Section VI: the three controllers on the high-speed
# circuit with nominal parameters and with the controller's model wrong by +/-20 % and +/-40 %
# in the front cornering stiffness Cf and in the mass m (Figs. 9-13), beside the LQR, MPC and
# pure pursuit baselines, and PBC-PI with gains chosen by the stability analysis
# (pbc_pi_margin: controllers/pbc_pi.py MARGIN_GAINS, `evaluate analyze --stability-map`).
# 6 x 9 x 3 = 162 runs of the model-based controllers, and 3 of pure pursuit, which is
# model-free (one run per seed, under model_error "nominal").
name: paper_comparison
description: >
  Reproduction of the paper's comparison on paper_circuit: SMC, I&I and PBC-PI with the
  paper's gains, PBC-PI again with the gains of the stability analysis (lam 0.5, kP = kI
  0.34: a gain margin of 2 at 5-30 m/s with the steering lag and the sensing delay), and the
  LQR, MPC and pure pursuit baselines with their default gains; sensing as in the paper (yaw rate and lateral error measured, sideslip and
  lateral-error rate from a Kalman filter); dry road known to the controllers; the
  controller's model nominal or with its front axle cornering stiffness Cf, or its mass m,
  scaled by 0.6, 0.8, 1.2 and 1.4; three seeds of the sensor noise. 25 cm is the
  safe-driving bound.
scenarios: [paper_circuit]
controllers:
  - smc
  - ii
  - pbc_pi
  - {name: pbc_pi_margin, controller: pbc_pi, gains: {lam: 0.5, kP: 0.34, kI: 0.34}}
  - lqr
  - mpc
  - pure_pursuit
friction:
  table: {dry: 1.0}
  known_to_controller: true
model_errors:
  nominal: {}
  Cf-40%: {Cf: 0.6}
  Cf-20%: {Cf: 0.8}
  Cf+20%: {Cf: 1.2}
  Cf+40%: {Cf: 1.4}
  m-40%: {m: 0.6}
  m-20%: {m: 0.8}
  m+20%: {m: 1.2}
  m+40%: {m: 1.4}
sensing: [estimated]
seeds: [0, 1, 2]
kpi: {lateral_bound: 0.25}
