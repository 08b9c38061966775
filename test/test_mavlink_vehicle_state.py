# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""read_vehicle_state against scripted ArduPilot-like and PX4-like peers."""

import threading
import time

from agwo_planner.mavlink import uploader
from agwo_planner.mavlink.vehicle import VehicleState
from mavlink_testkit import FakeAutopilot, home_near, NO_HOME, ORIGIN
import pytest

pytestmark = pytest.mark.timeout(60)

FAST = {'timeout_s': 0.3, 'retries': 1}


@pytest.fixture
def link(mavlink_client):
    def open_to(peer):
        conn = mavlink_client(peer)
        return conn, uploader.wait_heartbeat(conn, timeout_s=3.0)

    return open_to


def _read(link, peer, **kwargs):
    conn, target = link(peer)
    return uploader.read_vehicle_state(conn, target=target, **dict(FAST, **kwargs))


def test_ardupilot_home_at_the_plan_start_and_rtl_alt_in_centimetres(link):
    home = home_near(ORIGIN)
    with FakeAutopilot(ardupilot=True, home=home) as peer:
        state = _read(link, peer, autopilot='ardupilot')
    assert isinstance(state, VehicleState) and state.has_home
    assert state.home.lat == pytest.approx(ORIGIN[0], abs=1e-7)
    assert state.home.lon == pytest.approx(ORIGIN[1], abs=1e-7)
    assert state.home.alt == pytest.approx(ORIGIN[2], abs=1e-3)       # AMSL, mm / 1000
    assert state.position == state.home                                # standing at home
    assert state.rtl_alt_m == 15.0 and state.rtl_param == 'RTL_ALT'    # 1500 cm
    assert not state.returns_at_current_alt
    asked = [what for what, _ in peer.state_requests]
    assert {'home', 'position', 'param:RTL_ALT'} <= set(asked)


def test_home_ten_kilometres_off_is_reported_where_it_is(link):
    with FakeAutopilot(home=home_near(ORIGIN, north_m=10_000.0)) as peer:
        state = _read(link, peer)                # flavour from the heartbeat
    assert state.home.lat - ORIGIN[0] == pytest.approx(10_000.0 / 111_000.0, rel=0.01)
    assert state.home.lon == pytest.approx(ORIGIN[1], abs=1e-6)


@pytest.mark.parametrize('silent', [False, True], ids=['zeros', 'no-message'])
def test_no_home_yet_gives_none(link, silent):
    with FakeAutopilot(home=NO_HOME, no_home_silent=silent) as peer:
        state = _read(link, peer)
    assert state.home is None and not state.has_home and state.position is None
    assert state.rtl_alt_m == 15.0
    expected = 'no HOME_POSITION after 2 requests' if silent else 'no home yet'
    assert any(expected in note for note in state.notes), state.notes
    if silent:                                   # asked again in the second round
        assert [w for w, _ in peer.state_requests].count('home') == 2


def test_rtl_alt_zero_means_return_at_the_current_altitude(link):
    with FakeAutopilot(params={'RTL_ALT': 0}) as peer:
        state = _read(link, peer)
    assert state.rtl_alt_m == 0.0 and state.returns_at_current_alt
    assert any('returns at its current altitude' in note for note in state.notes)


@pytest.mark.parametrize('value', [45.5, 45], ids=['float', 'int-bytewise'])
def test_px4_rtl_return_alt_in_metres(link, value):
    with FakeAutopilot(ardupilot=False, params={'RTL_RETURN_ALT': value},
                       home=home_near(ORIGIN, east_m=30.0)) as peer:
        state = _read(link, peer)
    assert state.rtl_param == 'RTL_RETURN_ALT' and state.rtl_alt_m == float(value)
    assert state.home.lon > ORIGIN[1]


def test_old_stack_answers_only_get_home_position(link):
    with FakeAutopilot(request_message=False) as peer:
        state = _read(link, peer)
    assert state.has_home and state.position is None
    assert any('MAV_CMD_GET_HOME_POSITION' in note for note in state.notes)


def test_streamed_home_is_taken_when_requests_go_unanswered(link):
    with FakeAutopilot(request_message=False, stream_home=True, ardupilot=False) as peer:
        state = _read(link, peer)
    assert state.has_home and state.rtl_alt_m == 60.0


def test_vehicle_that_never_answers_gives_nones_within_the_bound(link):
    with FakeAutopilot(state_silent=True) as peer:
        t0 = time.monotonic()
        state = _read(link, peer, timeout_s=0.2, retries=2)
        elapsed = time.monotonic() - t0
    assert (state.home, state.position, state.rtl_alt_m, state.rtl_param) == \
        (None, None, None, '')
    assert len(state.notes) == 3
    # three rounds of three requests, then it ended (bound (retries + 1) * timeout_s)
    asked = [what for what, _ in peer.state_requests]
    assert asked.count('home') == 3 and asked.count('param:RTL_ALT') == 3
    assert elapsed >= 0.6


def test_cancel_event_ends_the_read(link):
    cancel = threading.Event()
    cancel.set()
    with FakeAutopilot(state_silent=True) as peer:
        with pytest.raises(uploader.MissionCancelledError) as info:
            _read(link, peer, cancel_event=cancel, timeout_s=5.0)
    assert info.value.phase == 'state' and info.value.result_name == 'CANCELLED'


def test_bad_arguments():
    target = uploader.Target(1, 1, 3, 2)
    with pytest.raises(ValueError, match='timeout_s must be a positive'):
        uploader.read_vehicle_state(None, target=target, timeout_s=0)
    with pytest.raises(ValueError, match="autopilot must be 'ardupilot', 'px4'"):
        uploader.read_vehicle_state(None, target=target, autopilot='inav')
