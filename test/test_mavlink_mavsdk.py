# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""Upload and download against MAVSDK's MissionRawServer (PyPI mavsdk 4.x) on loopback."""

import time

from agwo_planner.mavlink import build_mission
from agwo_planner.mavlink import uploader
from mavlink_testkit import clearance_verifier, detour_path, LossyProxy, MavsdkAutopilot, ORIGIN
import numpy as np
import pytest

pytestmark = pytest.mark.timeout(120)


@pytest.fixture(scope='module')
def autopilot():
    ap = MavsdkAutopilot()
    yield ap
    ap.close()


@pytest.fixture
def client(mavlink_client):
    return mavlink_client


def _mission(autopilot, **kwargs):
    return build_mission(detour_path(), ORIGIN, is_safe=clearance_verifier(),
                         autopilot=autopilot, **{'end_action': 'rtl', **kwargs})


@pytest.mark.parametrize('flavour, options', [
    ('px4', {'speed_m_s': 8.0, 'end_action': 'land'}),
    ('ardupilot', {'alt_frame': 'absolute', 'end_action': 'rtl'}),
])
def test_server_receives_exactly_the_built_items_and_download_matches(
        autopilot, client, flavour, options):
    mission = _mission(flavour, **options)
    progress = []
    before = len(autopilot.incoming)
    result = uploader.upload_mission(client(autopilot.port), mission, clear=True,
                                     progress=progress.append, heartbeat_timeout_s=5.0)
    assert result.ack == 'MAV_MISSION_ACCEPTED' and result.count == len(mission.items)
    assert (result.target.system, result.target.component) == (1, 1)
    received = autopilot.successful(after=before)
    assert len(autopilot.incoming) > before and received is not None
    # commands, frames, integer lat/lon, float32 altitudes and params, flags: all equal
    assert received == list(mission.items)
    assert [(i.command, i.frame, i.lat_e7, i.lon_e7, i.alt_m) for i in received] == \
        [(i.command, i.frame, i.lat_e7, i.lon_e7, i.alt_m) for i in mission.items]
    assert list(result.downloaded) == list(mission.items)
    assert result.comparison.ok and result.comparison.mismatches == ()
    if flavour == 'ardupilot':              # MAVSDK does not overwrite seq 0, we still say so
        assert 'seq 0 is the home position' in result.comparison.notes[0]
    assert autopilot.clears                 # MISSION_CLEAR_ALL reached the server
    u = result.upload
    assert (u.retries, u.restarts, u.nacks, u.legacy_requests) == (0, 0, 0, 0)
    assert u.duration_s < 2.0 and result.download.duration_s < 2.0
    phases = [p.phase for p in progress]
    assert phases[0] == 'heartbeat' and phases[-1] == 'done'
    assert [p.done for p in progress if p.phase == 'upload'][-1] == len(mission.items)


def test_upload_of_many_items(autopilot, client):
    t = np.linspace(0.0, 1.0, 2000)
    path = np.column_stack([20000.0 * t, 3000.0 * np.sin(12 * t), 1500.0 + 200.0 * t])
    mission = build_mission(path, ORIGIN, is_safe=lambda p: (True, ''), autopilot='px4',
                            max_deviation_h_m=0.5, max_deviation_v_m=0.5, max_items=400,
                            end_action='rtl')
    assert len(mission.items) > 100
    before = len(autopilot.incoming)
    result = uploader.upload_mission(client(autopilot.port), mission, heartbeat_timeout_s=5.0)
    assert autopilot.successful(after=before) == list(mission.items)
    assert result.comparison.ok
    print(f'\n{len(mission.items)} items: upload {result.upload.duration_s * 1e3:.1f} ms, '
          f'download {result.download.duration_s * 1e3:.1f} ms')


def _first_drop(rng, n):
    return next((i for i in range(n) if rng.random() < 0.2), None)


# Seeds chosen so that the first loss hits each kind of message (for a 7-item mission).
@pytest.mark.parametrize('seed', [3, 8, 0, 5, 134, 6],
                         ids=['count-lost', 'request0-lost', 'item1-lost', 'request2-lost',
                              'ack-lost', 'no-loss'])
def test_without_retries_loss_gives_the_predicted_timeout(client, seed):
    """With retries=0 the first dropped mission message decides the outcome, exactly."""
    mission = build_mission(detour_path(), ORIGIN, is_safe=clearance_verifier(),
                            autopilot='px4', max_deviation_h_m=80.0, max_deviation_v_m=80.0,
                            end_action='rtl')
    mission_items = list(mission.items)
    n_items = len(mission_items)
    assert n_items == 7                   # the seeds above were picked for 7 items
    # predict: up = COUNT, ITEM 0..n-1; down = REQUEST 0..n-1, ACK (causal until a drop)
    up = _first_drop(np.random.default_rng([seed, 0]), n_items + 1)
    down = _first_drop(np.random.default_rng([seed, 1]), n_items + 1)
    t_up = None if up is None else 2 * up               # positions in the exchange
    t_down = None if down is None else 2 * down + 1
    first = min(t for t in (t_up, t_down, 10 ** 9) if t is not None)
    with MavsdkAutopilot(timeout_s=0.3) as ap, \
            LossyProxy(ap.port, loss=0.2, seed=seed, mission_only=True) as proxy:
        conn = client(proxy.port)
        call = {'timeout_s': 0.15, 'item_timeout_s': 0.15, 'retries': 0, 'attempts': 1,
                'verify': False, 'heartbeat_timeout_s': 5.0}
        if first > 2 * n_items + 1:
            result = uploader.upload_mission(conn, mission_items, **call)
            assert result.ack == 'MAV_MISSION_ACCEPTED'
            assert [m.type for m in proxy.delivered('down', 'MISSION_ACK')] == [0]
            return
        with pytest.raises(uploader.MissionTimeoutError) as info:
            uploader.upload_mission(conn, mission_items, **call)
        err = info.value
        assert err.phase == 'upload' and err.result_name == 'TIMEOUT'
        if first in (0, 1):                # MISSION_COUNT or the first request lost
            assert err.seq == 0 and 'no MISSION_REQUEST for seq 0' in str(err), str(err)
        elif first == 2 * n_items + 1:     # the final ACK lost
            assert err.seq == n_items - 1 and 'no MISSION_ACK' in str(err), str(err)
        else:                              # item seq k-1 (first = 2k) or request k (2k+1)
            assert err.seq == first // 2 and 'stopped requesting' in str(err), str(err)
        assert not [m for m in proxy.delivered('down', 'MISSION_ACK') if m.type == 0]


def test_twenty_percent_loss_both_ways_succeeds_within_retries(client):
    mission = build_mission(detour_path(), ORIGIN, is_safe=clearance_verifier(),
                            autopilot='px4', max_deviation_h_m=80.0, max_deviation_v_m=80.0,
                            end_action='rtl')
    stats = []
    with MavsdkAutopilot(timeout_s=0.2) as ap:
        for seed in range(4):
            with LossyProxy(ap.port, loss=0.2, seed=seed) as proxy:
                before = len(ap.incoming)
                t0 = time.monotonic()
                result = uploader.upload_mission(
                    client(proxy.port), mission, timeout_s=0.3, item_timeout_s=0.3,
                    download_item_timeout_s=0.1, retries=5, attempts=5, heartbeat_timeout_s=5.0)
                elapsed = time.monotonic() - t0
            # success only after the server's ACCEPTED actually reached the client ...
            assert 0 in [m.type for m in proxy.delivered('down', 'MISSION_ACK')]
            # ... and the server holds exactly our mission, read back identically
            assert ap.successful(after=before) == list(mission.items)
            assert list(result.downloaded) == list(mission.items)
            dropped = proxy.dropped()
            assert dropped['up'] + dropped['down'] > 0
            u, d = result.upload, result.download
            stats.append((seed, elapsed, u.retries, u.timeouts, u.restarts,
                          u.duplicate_requests, d.retries, d.restarts, dropped))
    print('\nseed, s, upload re-sends/timeouts/restarts/duplicate requests, '
          'download re-sends/restarts, dropped mission messages')
    for row in stats:
        print(f'{row[0]}: {row[1]:.2f} s, {row[2]}/{row[3]}/{row[4]}/{row[5]}, '
              f'{row[6]}/{row[7]}, {row[8]}')


def test_vehicle_state_from_mavsdk_telemetry_and_param_servers(client):
    """Read HOME_POSITION (MAV_CMD_REQUEST_MESSAGE) and bytewise INT32 params from MAVSDK."""
    home = (-353632620, 1491652370, 584.25)
    with MavsdkAutopilot(home=home, params={'RTL_ALT': 2500, 'RTL_RETURN_ALT': 45.5}) as ap:
        conn = client(ap.port)
        target = uploader.wait_heartbeat(conn, timeout_s=5.0)
        states = {flavour: uploader.read_vehicle_state(conn, target=target, autopilot=flavour,
                                                       timeout_s=0.5, retries=1)
                  for flavour in ('ardupilot', 'px4')}
    for state in states.values():
        assert (round(state.home.lat * 1e7), round(state.home.lon * 1e7)) == home[:2]
        assert state.home.alt == pytest.approx(584.25, abs=1e-3)
    # an INT32 sent bytewise is recognised even when an ArduPilot cast was expected
    assert (states['ardupilot'].rtl_param, states['ardupilot'].rtl_alt_m) == ('RTL_ALT', 25.0)
    assert states['px4'].rtl_alt_m == 45.5
