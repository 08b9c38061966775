# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
Default bounds of the flight check, importable without the planner.

:mod:`agwo_planner.mavlink.flight` uses (and re-exports) them; the ``agwo mission``
parser shows them in ``--help`` without importing the flight check (numba, scipy).
"""

#: Horizontal half-width (m) of the track envelope around every leg (SITL: 3.1 m).
DEFAULT_ENVELOPE_H_M = 5.0
#: Vertical half-width (m) of the track envelope (SITL: 0.2 m).
DEFAULT_ENVELOPE_V_M = 1.0
#: Largest horizontal distance (m) of the vehicle's home from the plan's start.
DEFAULT_MAX_HOME_OFFSET_M = 10.0
#: Largest relative excess of the mission's eq. 4 cost over the path's.
DEFAULT_COST_TOLERANCE = 0.01
