# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
The mission bridge tests' world: a small scenario file, two planned paths and an unsafe one.

Used by test_bridge_logic.py (pure logic, no ROS) and test_ros_mission_bridge.py (the
node).  The planned paths come from ``plan()`` on the scenario that the bridge also
loads (``scenario_path``), and the expected missions from the pure ``build_verified``
with the planner's own verifier.
"""

from pathlib import Path as FilePath
import time

from agwo_planner.env.scenario import load_scenario
from agwo_planner.mavlink.flight import build_verified, FlightModel
from agwo_planner.mavlink.geodesy import geodetic_to_map_xy, GeoPoint
from agwo_planner.planning.cost import Limits
from agwo_planner.planning.planner import plan, PlannerConfig
from agwo_planner.planning.verify import verify_polyline
from mavlink_testkit import FakeAutopilot, home_near
import numpy as np

ORIGIN = (-35.363262, 149.165237, 584.0)
# A 2 x 1.5 km synthetic map (50 m cells, ground 100-180 m) with a 260 m threat peak on the
# straight line from the start to the goal.
SCENARIO = f"""
name: bridge_test
terrain: {{type: synthetic, size: [2000, 1500], cell: 50, seed: 3, relief_m: 80, base_m: 100}}
origin: [{ORIGIN[0]}, {ORIGIN[1]}, {ORIGIN[2]}]
peaks:
  - {{x: 1000, y: 750, height: 260, sigma_x: 150, sigma_y: 150}}
start: [100, 700, 200]
goal: [1900, 800, 200]
d_t_min: 10
d_t_max: 100
optimizer: {{pop_size: 20, max_iter: 60, seed: 1}}
"""
# Short protocol timeouts for the scripted peers (they re-request every 0.1 s).  0.4 s per
# request: a loaded CI run once missed all 4 answers to HOME_POSITION requests sent 0.2 s apart
# (the peer threads share the GIL with the node).
FAST_LINK = {'timeout_s': 0.4, 'item_timeout_s': 0.25, 'download_item_timeout_s': 0.1,
             'retries': 3, 'attempts': 2, 'heartbeat_timeout_s': 3.0}


class World:
    """
    The scenario file, its environment, two planned paths and an unsafe one.

    Parameters
    ----------
    folder : pathlib.Path
        Where the scenario file is written.

    """

    def __init__(self, folder):
        self.scenario_path = str(folder / 'bridge_test.yaml')
        FilePath(self.scenario_path).write_text(SCENARIO)
        self.scenario = load_scenario(self.scenario_path)
        self.env = self.scenario.environment
        config = PlannerConfig.from_dict(self.scenario.planner_options)
        first = plan(self.env, self.scenario.start, self.scenario.goal, config)
        second = plan(self.env, self.scenario.start, (1900.0, 300.0, 200.0),
                      config.replace(seed=2))
        assert first.success and second.success, (first.reason, second.reason)
        self.path, self.other_path = first.path, second.path
        # the straight line at 200 m runs through the 260 m peak
        self.unsafe_path = np.linspace(self.scenario.start, self.scenario.goal, 60)
        # the vehicle stands at the start, on the ground (its HOME_POSITION, AMSL)
        x, y = self.path[0, :2]
        lat_e7, lon_e7, alt = home_near(ORIGIN, east_m=x, north_m=y,
                                        up_m=float(self.env.dem.height(x, y)))
        self.home = (lat_e7, lon_e7, round(alt * 1000.0) / 1000.0)     # HOME_POSITION has mm
        self.model = FlightModel(self.env, d_t_min=self.scenario.d_t_min,
                                 d_t_max=self.scenario.d_t_max,
                                 limits=Limits(**self.scenario.limits))

    def is_safe(self, points):
        """
        Return ``(ok, reason)`` of the planner's verifier on a polyline.

        Parameters
        ----------
        points : numpy.ndarray
            The polyline ``(n, 3)``.

        Returns
        -------
        tuple
            Verdict and reason.

        """
        report = verify_polyline(self.env, points, d_t_min=self.scenario.d_t_min,
                                 limits=Limits(**self.scenario.limits))
        return report.ok, report.reason

    def mission(self, path=None, home=None, **kwargs):
        """
        Return the mission the bridge must upload to a vehicle with ``home``.

        Parameters
        ----------
        path : numpy.ndarray, optional
            The Path (default the first planned one).
        home : tuple, optional
            The vehicle's ``(lat_e7, lon_e7, alt_m)`` (default at the start).
        **kwargs
            More ``build_verified`` keywords (default ardupilot, end action land).

        Returns
        -------
        agwo_planner.mavlink.items.Mission
            The mission.

        """
        path = self.path if path is None else path
        lat_e7, lon_e7, alt = self.home if home is None else home
        lat, lon = lat_e7 * 1e-7, lon_e7 * 1e-7
        return build_verified(
            path, self.model, GeoPoint(*ORIGIN),
            home_xy=geodetic_to_map_xy(lat, lon, ORIGIN), home_alt_m=alt,
            home_latlon=(lat, lon), **{'autopilot': 'ardupilot', 'end_action': 'land',
                                       **kwargs}).mission


class Peers:
    """
    Start scripted autopilots (mavlink_testkit.FakeAutopilot) standing at a home.

    Parameters
    ----------
    home : tuple
        The vehicles' default ``(lat_e7, lon_e7, alt_m)`` HOME_POSITION.

    """

    def __init__(self, home):
        self.home = home
        self.started = []

    def __call__(self, **kwargs):
        """
        Start one autopilot on a free UDP port and return it.

        Parameters
        ----------
        **kwargs
            FakeAutopilot keywords (faults, ``home`` ...).

        Returns
        -------
        FakeAutopilot
            The running peer.

        """
        # re-request slower than the client answers even on a loaded machine, so that no
        # duplicate item races the final ACK (duplicates are tested in test_mavlink_*)
        kwargs.setdefault('rerequest_s', 0.6)
        kwargs.setdefault('home', self.home)
        peer = FakeAutopilot(**kwargs)
        peer.start()
        self.started.append(peer)
        return peer

    def close(self):
        """Stop every autopilot started."""
        for peer in self.started:
            peer.close()


def wait_for(predicate, timeout):
    """
    Wait until ``predicate()`` holds (an event seen by another thread) or the timeout.

    Parameters
    ----------
    predicate : callable
        The condition.
    timeout : float
        Seconds.

    Returns
    -------
    bool
        Whether it held.

    """
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.005)
    return bool(predicate())
