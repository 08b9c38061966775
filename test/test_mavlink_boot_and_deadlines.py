# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""The vehicle's boot window, overall deadlines and hostile peers (never a success)."""

import time

from agwo_planner.mavlink import build_mission
from agwo_planner.mavlink import uploader
from agwo_planner.mavlink.items import (MAV_MISSION_ERROR, MAV_MISSION_NO_SPACE,
                                        MAV_MISSION_OPERATION_CANCELLED, MissionItem)
from mavlink_testkit import (ARDUPILOT_BOOT, clearance_verifier, detour_path, FakeAutopilot,
                             home_near, ORIGIN)
import pytest

pytestmark = pytest.mark.timeout(60)

FAST = {'timeout_s': 0.2, 'item_timeout_s': 0.25, 'download_item_timeout_s': 0.1,
        'retries': 3, 'attempts': 2, 'heartbeat_timeout_s': 3.0}
# Tight settings for the hostile peers: their deadlines are about a second.
TIGHT = {'timeout_s': 0.1, 'item_timeout_s': 0.1, 'download_item_timeout_s': 0.1,
         'retries': 1, 'attempts': 1, 'heartbeat_timeout_s': 3.0}


@pytest.fixture
def link(mavlink_client):
    return mavlink_client


def _mission(**kwargs):
    return build_mission(detour_path(), ORIGIN, is_safe=clearance_verifier(),
                         autopilot='ardupilot', **{'end_action': 'rtl', **kwargs})


def _items(n=5):
    lat, lon, _ = home_near(ORIGIN)
    return [MissionItem(seq=i, frame=6, command=16, lat_e7=lat + 1000 * i, lon_e7=lon,
                        alt_m=50.0) for i in range(n)]


def _acks(peer, code):
    return [c for kind, c in peer.events if kind == 'ack' and c == code]


def _counts(peer):
    return [e for e in peer.events if e[0] == 'count']


# --- the boot window -------------------------------------------------------------------
def test_upload_during_the_ardupilot_boot_window_waits_and_succeeds(link):
    mission = _mission()
    progress = []
    with FakeAutopilot(home=home_near(ORIGIN), **ARDUPILOT_BOOT) as peer:
        result = uploader.upload_mission(link(peer), mission, progress=progress.append, **FAST)
    up = result.upload
    # the peer refused while booting; every refusal was retried, then it took the mission
    assert up.boot_refusals >= 1 and up.boot_refusals == len(_acks(peer, MAV_MISSION_NO_SPACE))
    assert len(_counts(peer)) > up.boot_refusals
    assert peer.mission == list(mission.items) and peer.uploads == 1
    assert result.comparison.ok and result.ack == 'MAV_MISSION_ACCEPTED'
    # items were requested only once the window (1.8 s after its first heartbeat) was over
    assert up.boot_wait_s > 0.9
    assert any('still booting' in note for note in result.notes), result.notes
    waits = [p.message for p in progress if p.message.startswith('vehicle not ready')]
    assert len(waits) == up.boot_refusals and 'MAV_MISSION_NO_SPACE' in waits[0]


def test_error_answers_while_booting_are_retried_too(link):
    with FakeAutopilot(count_result=MAV_MISSION_ERROR) as peer:
        with pytest.raises(uploader.MissionRejectedError) as info:
            uploader.upload_mission(link(peer), _items(), autopilot='ardupilot',
                                    boot_retry_s=0.6, verify=False, **FAST)
    assert info.value.result_name == 'MAV_MISSION_ERROR'
    assert len(_counts(peer)) >= 3                      # 0, 0.25, 0.75 s: retried


def test_permanent_no_space_fails_after_the_bound(link):
    with FakeAutopilot(count_result=MAV_MISSION_NO_SPACE) as peer:
        t0 = time.monotonic()
        with pytest.raises(uploader.MissionRejectedError) as info:
            uploader.upload_mission(link(peer), _items(), autopilot='ardupilot',
                                    boot_retry_s=1.0, verify=False, **FAST)
        elapsed = time.monotonic() - t0
    err = info.value
    assert err.result_name == 'MAV_MISSION_NO_SPACE' and err.phase == 'upload'
    assert err.seq is None
    refusals = len(_acks(peer, MAV_MISSION_NO_SPACE))
    # refusals at 0, 0.25, 0.75 s were retried; the one at 1.75 s (past 1 s) is final
    assert refusals == len(_counts(peer)) >= 3
    assert 'it kept refusing for' in str(err) and 'boot_retry_s 1)' in str(err)
    assert f'({refusals} answers;' in str(err)
    assert elapsed >= 1.0 and peer.uploads == 0


# --- deadlines ---------------------------------------------------------------------------
def test_deadline_formula():
    # (retries + 1) * (timeout + item timeout) + count * item timeout, per attempt
    assert uploader.transfer_deadline_s(20, timeout_s=1.5, item_timeout_s=1.5,
                                        retries=5) == pytest.approx(6 * 3.0 + 30.0)
    assert uploader.transfer_deadline_s(5, timeout_s=0.1, item_timeout_s=0.1,
                                        retries=1) == pytest.approx(0.4 + 0.5)
    assert uploader.transfer_deadline_s(0, timeout_s=0.2, item_timeout_s=0.1,
                                        retries=3) == pytest.approx(4 * 0.3)


def test_peer_that_re_requests_item_0_forever_ends_at_the_deadline(link):
    items = _items(5)
    expected = uploader.transfer_deadline_s(5, timeout_s=0.1, item_timeout_s=0.1, retries=1)
    with FakeAutopilot(ardupilot=False, stuck_at_seq=0) as peer:
        t0 = time.monotonic()
        with pytest.raises(uploader.MissionTimeoutError) as info:
            uploader.upload_mission(link(peer), items, autopilot='px4', verify=False,
                                    **dict(TIGHT, attempts=3))
        elapsed = time.monotonic() - t0
        time.sleep(0.1)                                 # let the cancel ACK arrive
    err = info.value
    assert err.phase == 'upload' and err.result_name == 'TIMEOUT' and err.seq == 1
    assert err.deadline_s == pytest.approx(expected) == pytest.approx(0.9)
    assert str(err) == ('upload did not complete within 0.9 s (5 items, timeout 0.1 s, item '
                        'timeout 0.1 s, 1 retries; attempt 1 of 3)')
    requests = [seq for kind, seq in peer.events if kind == 'request']
    assert len(requests) > 10 and set(requests) == {0}  # it really kept re-requesting
    assert len(_counts(peer)) == 1                      # a deadline is final: no restart
    assert peer.uploads == 0 and MAV_MISSION_OPERATION_CANCELLED in peer.gcs_acks
    assert elapsed >= expected
    print(f'\nre-request-forever peer: ended after {elapsed:.2f} s, deadline {expected:g} s, '
          f'{len(requests)} requests served')


def test_garbage_and_wrong_ids_never_make_an_upload(link):
    with FakeAutopilot(upload_garbage=True) as peer:
        with pytest.raises(uploader.MissionTimeoutError) as info:
            uploader.upload_mission(link(peer), _items(), autopilot='ardupilot', **TIGHT)
    assert info.value.seq == 0 and 'no MISSION_REQUEST for seq 0' in str(info.value)
    assert peer.uploads == 0


def test_peer_that_never_answers_the_mission_protocol(link):
    with FakeAutopilot(mute_mission=True) as peer:
        conn = link(peer)
        with pytest.raises(uploader.MissionTimeoutError, match='no MISSION_REQUEST for seq 0'):
            uploader.upload_mission(conn, _items(), autopilot='ardupilot', **TIGHT)
        target = uploader.wait_heartbeat(conn, timeout_s=3.0)
        with pytest.raises(uploader.MissionTimeoutError) as info:
            uploader.download_mission(conn, target=target, timeout_s=0.1, retries=1,
                                      attempts=2)
    assert info.value.phase == 'download'
    assert str(info.value).startswith('download: no MISSION_COUNT after 2 MISSION_REQUEST_LIST')


def test_download_count_above_the_cap_fails_at_once(link):
    items = _items()
    with FakeAutopilot(ardupilot=False, download_count=65535) as peer:
        conn = link(peer)
        with pytest.raises(uploader.MissionProtocolError) as info:
            uploader.upload_mission(conn, items, autopilot='px4', **TIGHT)
        assert peer.uploads == 1            # the upload itself went through
        assert 'the vehicle reports 65535 items, more than the 5 accepted' in str(info.value)
        target = uploader.wait_heartbeat(conn, timeout_s=3.0)
        with pytest.raises(uploader.MissionProtocolError) as info:
            uploader.download_mission(conn, target=target, timeout_s=0.1)
    err = info.value
    assert err.phase == 'download' and err.result_name == 'TOO_MANY_ITEMS'
    assert f'more than the {uploader.DEFAULT_MAX_DOWNLOAD_ITEMS} accepted' in str(err)
    assert not [e for e in peer.events if e[0] == 'request' and e[1] > 4]


def test_bad_item_in_a_download_names_the_phase_and_the_seq(link):
    with FakeAutopilot(ardupilot=False, download_fault='bad_item', download_fault_seq=2) as peer:
        with pytest.raises(uploader.MissionProtocolError) as info:
            uploader.upload_mission(link(peer), _items(), autopilot='px4', **TIGHT)
    err = info.value
    assert (err.phase, err.seq, err.result_name) == ('download', 2, 'BAD_ITEM')
    assert str(err).startswith('download: the vehicle sent an invalid item seq 2:')
    assert 'lat_e7' in str(err)


@pytest.mark.parametrize('fault', ['wrong_seq', 'garbage'])
def test_wrong_or_garbled_download_answers_time_out_naming_the_seq(link, fault):
    with FakeAutopilot(ardupilot=False, download_fault=fault) as peer:
        with pytest.raises(uploader.MissionTimeoutError) as info:
            uploader.upload_mission(link(peer), _items(), autopilot='px4', **TIGHT)
    err = info.value
    assert (err.phase, err.seq) == ('download', 0)
    assert str(err).startswith('download: no MISSION_ITEM_INT for seq 0 after 2 requests')
    assert peer.uploads == 1


def test_bad_boot_retry_argument():
    with pytest.raises(ValueError, match='boot_retry_s must be a finite number'):
        uploader.upload_mission(None, _items(), autopilot='px4', boot_retry_s=-1)


def test_command_answered_in_progress_for_ever_ends(link):
    with FakeAutopilot(start_result=5) as peer:
        with pytest.raises(uploader.MissionTimeoutError) as info:
            uploader.upload_mission(link(peer), _items(), autopilot='ardupilot', start=True,
                                    verify=False, **dict(TIGHT, timeout_s=0.3))
    assert info.value.phase == 'start'
    assert 'no COMMAND_ACK for MAV_CMD_MISSION_START' in str(info.value)
    assert peer.uploads == 1 and not peer.started
