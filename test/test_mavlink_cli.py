# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""``agwo mission``: upload to MAVSDK's MissionRawServer, export, download, exit codes."""

import io
import json
import re

from agwo_planner.cli import mission_cmd
from agwo_planner.mavlink import uploader  # noqa: F401  (MAVLink 2 before pymavlink)
from agwo_planner.mavlink.export import parse_wpl
from mavlink_testkit import (clearance_verifier, detour_path, FakeAutopilot, free_udp_port,
                             home_near, MavsdkAutopilot, ORIGIN)
import pytest

pytestmark = pytest.mark.timeout(60)


@pytest.fixture(scope='module')
def autopilot():
    ap = MavsdkAutopilot()
    yield ap
    ap.close()


# The hill of mavlink_testkit as a scenario: flat ground at map z 0 (the origin's altitude,
# 584 m AMSL) and a 300 m Gaussian hill at (1500, 0); the detour path flies 116 m above
# the datum around it.  The plan's own environment is what the mission is verified against.
HILL_SCENARIO = """name: hill
terrain: {type: flat, size: [3000, 1000], cell: 20, elevation: 0}
peaks:
  - {x: 1500, y: 0, height: 300, sigma_x: 400, sigma_y: 400}
start: [0, 0, 116]
goal: [3000, 0, 116]
d_t_min: 10
d_t_max: 300
"""
ALTITUDE = 116.0


def _write_plan(tmp_path, name='plan.json', **changes):
    scenario = tmp_path / 'hill.yaml'
    scenario.write_text(HILL_SCENARIO)
    doc = {'success': True, 'frame': 'map',
           'origin': {'lat': ORIGIN[0], 'lon': ORIGIN[1], 'alt': ORIGIN[2]},
           'path': detour_path(altitude=ALTITUDE).tolist(),
           'waypoints': detour_path(5, altitude=ALTITUDE).tolist(),
           'algorithm': 'agwo3', 'seed': 7, 'environment': {'scenario': str(scenario)},
           'd_t_min': 10.0, 'd_t_max': 300.0, 'limits': {},
           'config': {'pop_size': 12, 'max_iter': 40, 'seed': 1}}
    doc.update(changes)
    path = tmp_path / name
    path.write_text(json.dumps(doc))
    return str(path)


def _run(argv, is_safe=None):
    out, err = io.StringIO(), io.StringIO()
    code = mission_cmd.main(argv, is_safe=is_safe, out=out, err=err)
    return code, out.getvalue(), err.getvalue()


def test_upload_without_a_vehicle_home_is_refused(tmp_path, autopilot):
    # MAVSDK's MissionRawServer reports no HOME_POSITION: nothing may be uploaded
    plan = _write_plan(tmp_path)
    report = tmp_path / 'report.json'
    count = len(autopilot.incoming)
    code, out, err = _run(['mission', 'upload', '--plan', plan, '--url',
                           f'udpout:127.0.0.1:{autopilot.port}', '--autopilot', 'px4',
                           '--end', 'land', '--heartbeat-timeout', '5', '--retries', '1',
                           '--state-timeout', '0.3', '--json', str(report)])
    assert code == 1 and 'reports no home position' in err and 'Traceback' not in err
    assert len(autopilot.incoming) == count                      # nothing was sent
    assert json.loads(report.read_text())['ok'] is False


def _upload(tmp_path, peer, *extra, plan=None):
    report = tmp_path / 'upload.json'
    code, out, err = _run(['mission', 'upload', '--plan', plan or _write_plan(tmp_path),
                           '--url', f'udpout:127.0.0.1:{peer.port}', '--heartbeat-timeout',
                           '5', '--timeout', '0.3', '--retries', '3', '--state-timeout', '0.3',
                           '--json', str(report), *extra])
    doc = json.loads(report.read_text()) if report.exists() else None
    return code, out, err, doc


def test_upload_to_a_vehicle_at_the_start_returns_0_and_reports(tmp_path):
    with FakeAutopilot(ardupilot=False, home=home_near(ORIGIN)) as peer:
        code, out, err, doc = _upload(tmp_path, peer, '--autopilot', 'px4', '--speed', '6',
                                      '--end', 'land')
        received = list(peer.mission)
    assert code == 0, err
    assert f'mission: {len(received)} items for px4' in out
    assert 'upload: MAV_MISSION_ACCEPTED' in out and 'all match' in out
    assert "the vehicle's HOME_POSITION" in out and 'max deviation' in out
    assert [it.command for it in received][:2] == [22, 178] and received[-1].command == 21
    assert doc['ok'] and doc['vehicle']['ack'] == 'MAV_MISSION_ACCEPTED'
    assert doc['home']['offset_from_start_m'] < 0.05
    assert doc['fidelity']['max_deviation_h_m'] <= 10.0
    assert [leg['name'] for leg in doc['flight']['legs']] == ['takeoff', 'first leg',
                                                              'mission', 'landing']


def test_vehicle_home_10_km_away_is_refused_with_the_distance(tmp_path):
    with FakeAutopilot(ardupilot=True, home=home_near(ORIGIN, east_m=10000.0)) as peer:
        code, out, err, doc = _upload(tmp_path, peer, '--autopilot', 'ardupilot', '--end',
                                      'land')
        assert peer.uploads == 0
        distance = float(re.search(r'home is ([0-9.]+) m from', err).group(1))
        assert code == 1 and abs(distance - 10000.0) < 1.0 and '(limit 10 m)' in err
        # opting in verifies the takeoff there and the 10 km leg: off this 3 km map
        code, out, err, doc = _upload(tmp_path, peer, '--autopilot', 'ardupilot', '--end',
                                      'land', '--allow-home-offset')
        assert code == 1 and 'takeoff:' in err and 'outside the map' in err
        assert peer.uploads == 0


def test_rtl_uses_the_vehicles_return_altitude(tmp_path):
    # RTL_ALT 15 m: the return at 116 m goes straight through the 300 m hill
    with FakeAutopilot(ardupilot=True, home=home_near(ORIGIN), params={'RTL_ALT': 1500}) as peer:
        code, out, err, doc = _upload(tmp_path, peer, '--autopilot', 'ardupilot', '--end',
                                      'rtl')
        assert code == 1 and 'end action rtl refused: rtl leg: TERRAIN_CLEARANCE' in err
        assert peer.uploads == 0 and doc['rtl_alt_m'] == 15.0
    # RTL_ALT 400 m: the climb, the leg home above the hill and the descent all verify
    with FakeAutopilot(ardupilot=True, home=home_near(ORIGIN),
                       params={'RTL_ALT': 40000}) as peer:
        code, out, err, doc = _upload(tmp_path, peer, '--autopilot', 'ardupilot', '--end',
                                      'rtl')
        assert code == 0, err
        assert peer.mission[-1].command == 20 and doc['rtl_alt_m'] == 400.0
        assert [leg['name'] for leg in doc['flight']['legs']][-3:] == [
            'rtl climb', 'rtl leg', 'rtl descent']


def test_failed_plan_returns_1_with_the_reason(tmp_path):
    plan = _write_plan(tmp_path, success=False, reason='goal inside a mountain', path=[])
    code, out, err = _run(['mission', 'upload', '--plan', plan, '--url', 'udpout:127.0.0.1:9',
                           '--autopilot', 'ardupilot'])
    assert code == 1 and 'goal inside a mountain' in err and 'Traceback' not in err


@pytest.mark.parametrize('content, message', [
    ('{not json', 'is not JSON'),
    ('[1, 2, 3]', 'not an agwo plan file'),
    ('{"success": "yes"}', 'not an agwo plan file'),
    ('{"success": true, "path": [[0, 0]]}', 'list of at least two'),
    ('{"success": true, "path": [[0, 0, 0], [1, 1, NaN]]}', 'non-finite'),
    ('{"success": true, "frame": "odom", "path": [[0, 0, 0], [1, 1, 1]]}', 'frame must be'),
    ('{"success": true, "origin": {"lat": 95, "lon": 0, "alt": 0},'
     ' "path": [[0, 0, 0], [1, 1, 1]]}', 'lat must be within'),
])
def test_malformed_plan_returns_2(tmp_path, content, message):
    path = tmp_path / 'bad.json'
    path.write_text(content)
    code, out, err = _run(['mission', 'export', '--plan', str(path), '--format', 'wpl',
                           '--out', str(tmp_path / 'x.wp')])
    assert code == 2 and message in err and 'Traceback' not in err


def test_bad_input_and_failures_exit_codes(tmp_path):
    plan = _write_plan(tmp_path)
    export = ['mission', 'export', '--plan', plan, '--format', 'wpl',
              '--out', str(tmp_path / 'x.wp')]
    assert _run(['mission', 'export', '--plan', str(tmp_path / 'missing.json'), '--format',
                 'wpl', '--out', 'x'])[0] == 2
    assert _run(['mission', 'upload', '--plan', plan, '--url', 'udpout:x:1',
                 '--autopilot', 'nope'])[0] == 2  # argparse
    assert _run(export + ['--speed', '-3'])[0] == 2
    no_origin = _write_plan(tmp_path, 'no_origin.json', origin=None)
    code, _, err = _run(['mission', 'export', '--plan', no_origin, '--format', 'wpl', '--out',
                         str(tmp_path / 'y.wp')])
    assert code == 2 and '--origin' in err
    # an extra verifier can only add refusals, never remove the plan's own checks
    code, _, err = _run(export, is_safe=lambda p: (False, 'inside a no-fly zone'))
    assert code == 1 and 'unsafe mission' in err and 'inside a no-fly zone' in err, err
    code, _, err = _run(['mission', 'upload', '--plan', plan, '--url', 'serial-port-9',
                         '--autopilot', 'px4'])
    assert code == 2 and '--url must be' in err
    assert _run(export + ['--envelope', '5'])[0] == 2
    assert _run(export + ['--max-dev-h', '-1'])[0] == 2


def test_unverifiable_path_is_refused(tmp_path):
    # no environment in the plan: nothing to verify the mission and the flight against,
    # even with a verifier of the legs
    plan = _write_plan(tmp_path, environment=None)
    code, _, err = _run(['mission', 'export', '--plan', plan, '--format', 'wpl', '--out',
                         str(tmp_path / 'x.wp')], is_safe=clearance_verifier())
    assert code == 1 and 'unverified path' in err
    assert not (tmp_path / 'x.wp').exists()


def test_no_autopilot_returns_1(tmp_path):
    code, _, err = _run(['mission', 'upload', '--plan', _write_plan(tmp_path), '--url',
                         f'udpout:127.0.0.1:{free_udp_port()}', '--autopilot', 'ardupilot',
                         '--heartbeat-timeout', '0.3'])
    assert code == 1 and 'heartbeat failed (TIMEOUT)' in err


def test_export_through_the_agwo_command_returns_by_default(tmp_path):
    from agwo_planner.cli.main import main

    out = tmp_path / 'm.waypoints'
    assert main(['mission', 'export', '--plan', _write_plan(tmp_path), '--format', 'wpl',
                 '--out', str(out), '--autopilot', 'px4']) == 0
    items = parse_wpl(out.read_text())
    # the default end action is a planned, verified return path, then NAV_LAND at the start
    assert items[0].command == 22 and items[-1].command == 21
    assert [it.command for it in items[1:-1]] == [16] * (len(items) - 2)
    land = items[-1]
    assert abs(land.lat_deg - ORIGIN[0]) < 1e-6 and abs(land.lon_deg - ORIGIN[1]) < 1e-6


def test_plan_then_export_with_the_planners_verifier(tmp_path):
    """End to end: ``agwo plan --json`` then ``agwo mission export`` re-verifies."""
    pytest.importorskip('agwo_planner.planning.verify')
    from agwo_planner.cli.main import main

    plan = tmp_path / 'paper.json'
    assert main(['plan', '--json', str(plan), '--iters', '40', '--quiet']) == 0
    out = tmp_path / 'paper.plan'
    assert main(['mission', 'export', '--plan', str(plan), '--origin=-35.36,149.16,0',
                 '--format', 'qgc-plan', '--out', str(out), '--end', 'land']) == 0
    doc = json.loads(out.read_text())
    assert doc['mission']['items'][0]['command'] == 22
