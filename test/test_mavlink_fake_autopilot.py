# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""Uploader against scripted ArduPilot-like and PX4-like peers, and injected faults."""

import threading
import time

from agwo_planner.mavlink import build_mission
from agwo_planner.mavlink import uploader
from agwo_planner.mavlink.items import (compare_missions, MAV_MISSION_DENIED,
                                        MAV_MISSION_ERROR, MAV_MISSION_INVALID_SEQUENCE,
                                        MAV_MISSION_NO_SPACE, MAV_MISSION_OPERATION_CANCELLED,
                                        MissionItem)
from mavlink_testkit import (clearance_verifier, detour_path, FakeAutopilot, ORIGIN,
                             PX4_FRAMES)
import pytest

pytestmark = pytest.mark.timeout(60)

# Short protocol timeouts: the fake re-requests every 0.1 s.
FAST = {'timeout_s': 0.2, 'item_timeout_s': 0.25, 'download_item_timeout_s': 0.1,
        'retries': 3, 'attempts': 2, 'heartbeat_timeout_s': 3.0}


@pytest.fixture
def link(mavlink_client):
    return mavlink_client


def _mission(autopilot='ardupilot', **kwargs):
    return build_mission(detour_path(), ORIGIN, is_safe=clearance_verifier(),
                         autopilot=autopilot, **{'end_action': 'rtl', **kwargs})


def _acks(peer):
    return [code for kind, code in peer.events if kind == 'ack']


def test_ardupilot_quirks_legacy_requests_nack_and_home_at_seq0(link):
    mission = _mission(speed_m_s=5.0)
    n = len(mission.items)
    with FakeAutopilot(ardupilot=True, duplicate_request_at=3) as peer:
        result = uploader.upload_mission(link(peer), mission, **FAST)
    # the heartbeat filter skipped the camera (compid 100) and the GCS (compid 190)
    assert (result.target.system, result.target.component, result.target.autopilot) == (1, 1, 3)
    u = result.upload
    # every request was the legacy MISSION_REQUEST, answered with MISSION_ITEM_INT
    assert u.legacy_requests == n + 1 and u.duplicate_requests == 1
    # our answer to the duplicate arrived out of sequence: NACKed, and the upload went on
    assert ('nack', 3) in peer.events and u.nacks == 1
    assert _acks(peer) == [MAV_MISSION_INVALID_SEQUENCE, 0]
    assert peer.mission == list(mission.items) and peer.uploads == 1
    # the download reports the vehicle's own home at seq 0, plain frames, cm altitudes
    down = result.downloaded
    assert (down[0].lat_e7, down[0].lon_e7, down[0].alt_m) == peer.home[:2] + (peer.home[2],)
    assert down[0] != mission.items[0]
    assert {it.frame for it in down[1:] if it.has_location} == {3}
    assert result.comparison.ok
    assert any('seq 0 is the home position' in note for note in result.notes)


def test_px4_like_peer_rejects_terrain_frame(link):
    mission = _mission('px4')
    items = [it.replace(frame=11) if it.has_location and it.seq >= 2 else it
             for it in mission.items]
    with FakeAutopilot(ardupilot=False, supported_frames=PX4_FRAMES) as peer:
        with pytest.raises(uploader.MissionRejectedError) as info:
            uploader.upload_mission(link(peer), items, autopilot='px4', **FAST)
    err = info.value
    assert err.result_name == 'MAV_MISSION_UNSUPPORTED_FRAME' and err.result == 2
    assert err.seq == 2 and err.phase == 'upload'
    assert 'MAV_MISSION_UNSUPPORTED_FRAME after item seq 2' in str(err)
    assert 'frame 11' in str(err)
    assert peer.uploads == 0 and peer.mission == []
    # and the same peer takes the relative-altitude mission
    with FakeAutopilot(ardupilot=False, supported_frames=PX4_FRAMES) as peer:
        result = uploader.upload_mission(link(peer), mission, **FAST)
    assert result.upload.legacy_requests == 0 and peer.mission == list(mission.items)


def test_wrong_flavour_is_refused_before_any_upload(link):
    with FakeAutopilot(ardupilot=False) as peer:
        with pytest.raises(uploader.MissionUploadError, match='built for ardupilot') as info:
            uploader.upload_mission(link(peer), _mission('ardupilot'), **FAST)
    assert info.value.result_name == 'WRONG_AUTOPILOT'
    assert not [e for e in peer.events if e[0] == 'count']


@pytest.mark.parametrize('code, name, boot_retry_s', [
    (MAV_MISSION_DENIED, 'MAV_MISSION_DENIED', 5.0),       # never a boot refusal
    (MAV_MISSION_NO_SPACE, 'MAV_MISSION_NO_SPACE', 0.0),   # boot retries disabled
])
def test_count_refused_at_once(link, code, name, boot_retry_s):
    with FakeAutopilot(count_result=code) as peer:
        t0 = time.monotonic()
        with pytest.raises(uploader.MissionRejectedError) as info:
            uploader.upload_mission(link(peer), _mission(), boot_retry_s=boot_retry_s, **FAST)
    assert time.monotonic() - t0 < 1.5                 # errors end at once, no retries
    assert info.value.result_name == name and info.value.seq is None
    assert f'{name} in answer to MISSION_COUNT' in str(info.value)
    assert 'kept refusing' not in str(info.value)
    assert [e for e in peer.events if e[0] == 'count'] == [('count', len(_mission().items))]


@pytest.mark.parametrize('code, name', [(MAV_MISSION_ERROR, 'MAV_MISSION_ERROR'),
                                        (MAV_MISSION_OPERATION_CANCELLED,
                                         'MAV_MISSION_OPERATION_CANCELLED')])
def test_error_ack_mid_transfer(link, code, name):
    with FakeAutopilot(fail_at_seq=4, fail_result=code) as peer:
        with pytest.raises(uploader.MissionRejectedError) as info:
            uploader.upload_mission(link(peer), _mission(), **FAST)
    assert info.value.result_name == name and info.value.seq == 4
    assert f'{name} after item seq 4' in str(info.value)
    assert peer.uploads == 0


def test_peer_that_never_acks_times_out_after_restarting(link):
    mission = _mission()
    with FakeAutopilot(never_ack=True) as peer:
        with pytest.raises(uploader.MissionTimeoutError) as info:
            uploader.upload_mission(link(peer), mission, **FAST)
    err = info.value
    assert err.result_name == 'TIMEOUT' and err.seq == len(mission.items) - 1
    assert 'no MISSION_ACK within 1 s after the last item' in str(err)
    # one restart (attempts=2): two complete transfers, and the last item never re-sent
    assert [e for e in peer.events if e[0] == 'count'] == [('count', len(mission.items))] * 2
    assert peer.uploads == 0 and _acks(peer) == []


def test_peer_that_goes_silent_mid_transfer(link):
    with FakeAutopilot(silent_after_seq=2) as peer:
        t0 = time.monotonic()
        with pytest.raises(uploader.MissionTimeoutError) as info:
            uploader.upload_mission(link(peer), _mission(), **FAST)
        elapsed = time.monotonic() - t0
    err = info.value
    # the restart's MISSION_COUNTs go unanswered too: that is the error reported
    assert err.result_name == 'TIMEOUT' and err.seq == 0
    assert 'no MISSION_REQUEST for seq 0 after 4 MISSION_COUNT' in str(err)
    # (retries + 1) waits of 0.25 s for a request, then 4 COUNTs 0.2 s apart
    assert 1.5 < elapsed < 4.0


def test_stale_accepted_ack_is_not_success(link):
    with FakeAutopilot(premature_ack=True) as peer:
        with pytest.raises(uploader.MissionTimeoutError, match='no MISSION_REQUEST for seq 0'):
            uploader.upload_mission(link(peer), _mission(), **FAST)
    assert _acks(peer)[0] == 0          # an ACCEPTED was sent, and was not taken as success


def test_cancel_event_stops_the_upload_and_tells_the_vehicle(link):
    cancel = threading.Event()
    with FakeAutopilot(never_ack=True) as peer:
        timer = threading.Timer(0.5, cancel.set)
        timer.start()
        t0 = time.monotonic()
        with pytest.raises(uploader.MissionCancelledError) as info:
            uploader.upload_mission(link(peer), _mission(), cancel_event=cancel,
                                    **dict(FAST, item_timeout_s=5.0))
        elapsed = time.monotonic() - t0
        time.sleep(0.1)
        timer.join()
    assert info.value.result_name == 'CANCELLED' and 0.4 < elapsed < 2.0
    assert MAV_MISSION_OPERATION_CANCELLED in peer.gcs_acks


def test_clear_set_current_and_start_only_when_asked(link):
    mission = _mission()
    with FakeAutopilot() as peer:
        uploader.upload_mission(link(peer), mission, **FAST)
        assert (peer.clears, peer.current, peer.started) == (0, None, False)
    with FakeAutopilot() as peer:
        result = uploader.upload_mission(link(peer), mission, clear=True, start=True, **FAST)
    assert peer.clears == 1 and peer.current == 1 and peer.started
    assert result.started and result.current_set == 1
    with FakeAutopilot(start_result=4) as peer:
        with pytest.raises(uploader.MissionRejectedError) as info:
            uploader.upload_mission(link(peer), mission, start=True, **FAST)
    assert info.value.phase == 'start' and info.value.result_name == 'MAV_RESULT_FAILED'
    assert peer.uploads == 1 and not peer.started


def test_set_current_falls_back_to_the_legacy_message(link):
    with FakeAutopilot(set_current_command=False) as peer:
        result = uploader.upload_mission(link(peer), _mission(), set_current_seq=2, **FAST)
    assert peer.current == 2 and result.current_set == 2 and not result.started
    assert 'MISSION_SET_CURRENT confirmed by MISSION_CURRENT' in result.notes


def test_no_autopilot_heartbeat(link):
    with FakeAutopilot(autopilot=8) as peer:          # only MAV_AUTOPILOT_INVALID components
        with pytest.raises(uploader.MissionTimeoutError, match='no autopilot heartbeat') as info:
            uploader.upload_mission(link(peer), _mission(), **dict(FAST,
                                                                   heartbeat_timeout_s=0.6))
    assert info.value.phase == 'heartbeat'
    assert '1/1' in str(info.value) and '1/100' in str(info.value)


@pytest.mark.parametrize('seed', range(6))
def test_twenty_percent_loss_against_the_ardupilot_like_peer(link, seed):
    mission = _mission(speed_m_s=5.0)
    with FakeAutopilot(loss=0.2, seed=seed) as peer:
        result = uploader.upload_mission(link(peer), mission,
                                         **dict(FAST, retries=5, attempts=5))
    assert 0 in _acks(peer) and peer.mission == list(mission.items)
    assert result.comparison.ok and len(result.downloaded) == len(mission.items)
    u = result.upload
    print(f'\nseed {seed}: upload {u.duration_s:.2f} s, {u.retries} re-sends, {u.timeouts} '
          f'timeouts, {u.restarts} restarts, {u.duplicate_requests} duplicate requests, '
          f'{u.nacks} NACKs; download {result.download.retries} re-sends')


def test_truncated_centimetres_above_1024_m_still_compare_equal(link):
    """Compare truncated cm equal: above 1024 m float32 adds up to 0.1 mm to the 1 cm."""
    lat, lon = -353632620, 1491652370
    items = [MissionItem(seq=i, frame=5, command=16, lat_e7=lat + 1000 * i, lon_e7=lon,
                         alt_m=alt) for i, alt in enumerate([0.0, 1024.08, 1024.2, 2500.37])]
    with FakeAutopilot(ardupilot=True) as peer:
        result = uploader.upload_mission(link(peer), items, autopilot='ardupilot', **FAST)
    down = result.downloaded
    errors = [a.alt_m - b.alt_m for a, b in zip(items[1:], down[1:])]
    assert all(0 <= e < uploader.ALT_TOLERANCE_M for e in errors), errors
    assert max(errors) > 0.01                 # beyond items.compare_missions' 1 cm default
    assert not compare_missions(items, down, home_at_seq0=True).ok
    assert result.comparison.ok
