# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
Measure the mission thinning and its fidelity on the packaged scenarios.

Plans each scenario (its own optimizer settings), then thins the dense path with the
default deviation bounds under the full check of :class:`FlightModel.path_checker`
(envelope verification, crash probability, eq. 4 cost), timing it and counting the
checks, and verifies the autopilot's RTL at 15 m.  The Christmas scenario needs
``AGWO_DATA_DIR`` (the folder of ChrismasTerrain.tif); the paper one is synthetic.

Usage: ``python scripts/bench_mission_fidelity.py [--scenario paper christmas]``; prints
one JSON object.
"""

import argparse
import json
from pathlib import Path
import sys
import time

from agwo_planner.env.scenario import load_scenario
from agwo_planner.mavlink.flight import FlightModel, verify_flight
from agwo_planner.mavlink.thinning import thin_path_indices
from agwo_planner.planning.planner import plan, PlannerConfig
import numpy as np

SCENARIOS = Path(__file__).resolve().parents[1] / 'agwo_planner' / 'data' / 'scenarios'


def measure(name):
    """Return the thinning and fidelity numbers of one packaged scenario."""
    scenario = load_scenario(SCENARIOS / f'{name}.yaml')
    env = scenario.environment
    config = PlannerConfig.from_dict(dict(scenario.planner_options))
    result = plan(env, scenario.start, scenario.goal, config)
    if not result.success:
        return {'scenario': name, 'error': result.reason}
    path = np.asarray(result.path)
    model = FlightModel(env, d_t_min=config.d_t_min, d_t_max=config.d_t_max,
                        limits=config.limits, weights=config.weights)
    check = model.path_checker(path)
    calls = []

    def counted(points):
        t0 = time.perf_counter()
        verdict = check(points)
        calls.append(time.perf_counter() - t0)
        return verdict

    t0 = time.perf_counter()
    keep = thin_path_indices(path, counted, max_items=190)
    thin_s = time.perf_counter() - t0
    ground = float(env.dem.height(*path[0, :2])) if env.dem is not None else \
        float(env.terrain.height(*path[0, :2]))
    rtl = verify_flight(model, home=(path[0, 0], path[0, 1], ground), takeoff_z=path[0, 2],
                        waypoints=path[keep], end='rtl', rtl_alt_m=15.0,
                        max_probability=model.reference(path)[0])
    return {'scenario': name, 'path_points': len(path), 'thin_s': thin_s,
            'checks': len(calls), 'check_ms_mean': 1e3 * float(np.mean(calls)),
            'fidelity': model.fidelity(path, keep),
            'rtl_15m': {'ok': rtl.ok, 'reason': rtl.reason}}


def main(argv=None):
    """Print the measurements as JSON."""
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--scenario', nargs='+', default=['paper', 'christmas'])
    args = parser.parse_args(argv)
    json.dump([measure(name) for name in args.scenario], sys.stdout, indent=1)
    print()
    return 0


if __name__ == '__main__':
    sys.exit(main())
