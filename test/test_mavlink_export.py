# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""Mission files: QGroundControl ``.plan`` structure and ``QGC WPL 110`` via pymavlink."""

import json
import math

from agwo_planner.mavlink import build_mission
from agwo_planner.mavlink.export import parse_wpl, qgc_plan, wpl_text, write_mission_file
from agwo_planner.mavlink.items import FRAME_FROM_INT
from mavlink_testkit import clearance_verifier, detour_path, ORIGIN
import numpy as np
from pymavlink import mavwp
import pytest


def _mission(autopilot, **kwargs):
    return build_mission(detour_path(), ORIGIN, is_safe=clearance_verifier(),
                         autopilot=autopilot, speed_m_s=6.0, **{'end_action': 'rtl', **kwargs})


def _f32(value):
    return float(np.float32(value))


@pytest.mark.parametrize('autopilot, firmware', [('ardupilot', 3), ('px4', 12)])
def test_qgc_plan_has_qgroundcontrols_structure(tmp_path, autopilot, firmware):
    m = _mission(autopilot)
    out = tmp_path / 'mission.plan'
    write_mission_file(out, m.items, fmt='qgc-plan', autopilot=autopilot, home=m.home,
                       hover_speed_m_s=m.speed_m_s)
    doc = json.loads(out.read_text())
    assert doc['fileType'] == 'Plan' and doc['version'] == 1
    assert isinstance(doc['groundStation'], str)
    assert doc['geoFence'] == {'circles': [], 'polygons': [], 'version': 2}
    assert doc['rallyPoints'] == {'points': [], 'version': 2}
    mission = doc['mission']
    assert mission['version'] == 2 and mission['firmwareType'] == firmware
    assert mission['vehicleType'] == 2 and mission['hoverSpeed'] == 6.0
    assert isinstance(mission['cruiseSpeed'], float)
    assert mission['plannedHomePosition'] == [m.home.lat, m.home.lon, m.home.alt]
    # QGC keeps home out of the item list and adds it itself for ArduPilot
    body = m.items[1:] if autopilot == 'ardupilot' else m.items
    assert len(mission['items']) == len(body)
    for jump_id, (entry, item) in enumerate(zip(mission['items'], body), start=1):
        assert entry['type'] == 'SimpleItem' and entry['doJumpId'] == jump_id
        assert entry['command'] == item.command and entry['autoContinue'] is True
        assert entry['frame'] == FRAME_FROM_INT.get(item.frame, item.frame)
        params = entry['params']
        assert len(params) == 7
        assert [None if math.isnan(p) else p for p in item.params] == params[:4]
        if item.has_location:
            assert entry['AltitudeMode'] == 1 and entry['AMSLAltAboveTerrain'] is None
            assert entry['Altitude'] == item.alt_m == params[6]
            # both rounding and truncating readers recover the wire integers
            for reader in (round, int):
                assert reader(params[4] * 1e7) == item.lat_e7
                assert reader(params[5] * 1e7) == item.lon_e7
        else:
            assert 'AltitudeMode' not in entry and params[4:] == [0.0, 0.0, 0.0]
    assert mission['globalPlanAltitudeMode'] == 1


@pytest.mark.parametrize('autopilot', ['ardupilot', 'px4'])
def test_wpl_loads_with_pymavlinks_own_loader(tmp_path, autopilot):
    m = _mission(autopilot, end_action='land')
    out = tmp_path / 'mission.waypoints'
    write_mission_file(out, m.items, fmt='wpl', autopilot=autopilot)
    assert out.read_text().splitlines()[0] == 'QGC WPL 110'
    loader = mavwp.MAVWPLoader()
    assert loader.load(str(out)) == len(m.items)
    for i, item in enumerate(m.items):
        w = loader.wp(i)
        assert (w.seq, w.command, w.current, w.autocontinue) == \
            (item.seq, item.command, item.current, item.autocontinue)
        assert w.frame == FRAME_FROM_INT.get(item.frame, item.frame)
        got = [_f32(p) for p in (w.param1, w.param2, w.param3, w.param4)]
        assert all((math.isnan(a) and math.isnan(b)) or a == b for a, b in zip(got, item.params))
        assert _f32(w.z) == item.alt_m
        if item.has_location:
            # pymavlink keeps float degrees; MAVProxy sends int(x * 1e7), we round
            for reader in (round, int):
                assert reader(w.x * 1e7) == item.lat_e7 and reader(w.y * 1e7) == item.lon_e7
        else:
            assert (w.x, w.y) == (0.0, 0.0)
    # and our own reader gives back the very same items
    assert parse_wpl(out.read_text()) == list(m.items)


def test_wpl_text_shape_and_parse_errors():
    m = _mission('ardupilot')
    lines = wpl_text(m.items).splitlines()
    assert len(lines) == len(m.items) + 1
    assert all(len(line.split('\t')) == 12 for line in lines[1:])
    home = lines[1].split('\t')
    assert home[:4] == ['0', '1', '0', '16']          # seq 0 current, frame GLOBAL, WAYPOINT
    with pytest.raises(ValueError, match='must start with'):
        parse_wpl('QGC WPL 100\n')
    with pytest.raises(ValueError, match='line 2 must have 12 fields'):
        parse_wpl('QGC WPL 110\n0\t1\t0\n')


def test_qgc_plan_errors():
    with pytest.raises(ValueError, match='home item at seq 0'):
        qgc_plan([], autopilot='ardupilot')
    with pytest.raises(ValueError, match="fmt must be 'qgc-plan' or 'wpl'"):
        write_mission_file('/dev/null', [], fmt='kml', autopilot='px4')
