"""The one home of the run defaults (as python-control's ``config.defaults``).

Every value a run takes when nobody sets it lives here, read by ``evaluate run``
(:mod:`evaluator.cosim.cli`), campaign files (:mod:`evaluator.campaign`), the co-simulation's
:class:`~evaluator.cosim.loop.RunConfig` and the SUMO-free :func:`~evaluator.standalone.run_standalone`.
Changing a number here changes it for all of them (and, for campaigns, the run ids: the
resolved value is part of a run's identity). Plain constants, no imports: any module may read
them.
"""

from __future__ import annotations

import math

# ---------------------------------------------------------------- time steps [s]
SUMO_DT = 0.1
"""SUMO step [s]: how often the ego is placed in SUMO and the traffic moves."""
CONTROL_DT = 0.01
"""Controller step [s]: sense -> control -> log."""
PLANT_DT = 0.001
"""Plant integration step [s]; ``min(SUMO_DT, CONTROL_DT)`` must be a whole multiple of it."""

# ---------------------------------------------------------------- what runs
VEHICLE = "rajamani_sedan"
"""Vehicle preset of the truth (and of the controller's model) when none is named."""
PLANT = "nonlinear"
"""Plant model (:data:`evaluator.vehicle.plants.PLANT_MODELS`)."""
SENSING = "ideal"
"""Sensing mode (:data:`evaluator.sensing.sensors.SENSING_MODES`)."""
SEED = 0
"""Run seed: SUMO's ``--seed`` and the run's random generator."""
ACTUATOR_TIME_CONSTANT = 0.05
"""Assumed lag of the steering position loop [s] (a bandwidth of about 3 Hz, the order of an
electric power steering position controller); campaign plant variants can change it."""
ROAD_MU = 1.0
"""Friction [-] of the controller's model when the road's is not given (``evaluate run``
without ``--mu``, a campaign's ``friction.assumed_mu``)."""

# ---------------------------------------------------------------- limits of a run
MAX_LATERAL_ERROR = 3.0
"""|lateral error| [m] beyond which a run has ``diverged``."""
MAX_HEADING_ERROR = math.pi / 2
"""|heading error| [rad] beyond which a run has ``diverged``."""
DESYNC_THRESHOLD = 0.1
"""Distance [m] between SUMO's ego front bumper and the plant's that ends a run with ``desync``."""
WALL_TIME = 600.0
"""Wall-clock limit of one run [s] (status ``timeout``)."""
MAX_RUNS = 5000
"""Most runs a campaign may expand to unless its ``max_runs`` key is raised (a size guard)."""

# ---------------------------------------------------------------- SUMO-free runs
STANDALONE_SPEED = 20.0
"""Constant speed of a SUMO-free run [m/s]."""
STANDALONE_DURATION = 10.0
"""Duration of a SUMO-free run [s]."""
