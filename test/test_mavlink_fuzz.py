# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""A fast subset of the hostile-peer fuzz (scripts/fuzz_mavlink.py runs the full one)."""

from agwo_planner.mavlink.items import MissionItem
import mavlink_fuzzkit as fk
import pytest

pytestmark = pytest.mark.timeout(120)


def _subset():
    """Return one peer of each of several modes: the one with the shortest upload deadline."""
    best = {}
    for c in fk.peer_configs(3 * len(fk.MODES), seed=11):
        if c.mode not in best or fk.stated_deadlines(c)['upload'] \
                < fk.stated_deadlines(best[c.mode])['upload']:
            best[c.mode] = c
    clean = fk.PeerConfig('clean', {'ardupilot': True, 'seed': 1}, 0.0, 6,
                          {'timeout_s': 0.3, 'item_timeout_s': 0.3,
                           'download_item_timeout_s': 0.1, 'retries': 2, 'attempts': 2},
                          0.0, 6, 1, 'clean')
    modes = ('cooperative', 'stuck_at_seq', 'altered', 'upload_garbage', 'download_count',
             'fail_at_seq', 'never_ack', 'garbage')
    return [clean] + [best[m] for m in modes]


def test_the_generator_is_seeded_and_covers_every_mode():
    a, b = fk.peer_configs(len(fk.MODES), 5), fk.peer_configs(len(fk.MODES), 5)
    assert [c.label for c in a] == [c.label for c in b]
    assert [c.label for c in a] != [c.label for c in fk.peer_configs(len(fk.MODES), 6)]
    assert {c.mode for c in a} == set(fk.MODES)


def test_the_checks_catch_a_wrong_success():
    class Peer:                                     # what the checks read of a peer
        mission, download_count = [], None
        served = {}

    item = MissionItem(seq=0, frame=6, command=16, lat_e7=-353630000, lon_e7=1491650000,
                       alt_m=50.0)
    peer = Peer()
    peer.mission = [item]
    peer.served = {0: item.to_dict()}
    assert fk._check_download([item], peer, 1) == ''
    assert 'differs' in fk._check_download([item.replace(lat_e7=item.lat_e7 + 1)], peer, 1)
    assert 'more than max_count' in fk._check_download([item, item], peer, 1)
    peer.download_count = 2
    assert 'reported 2' in fk._check_download([item], peer, 5)


def test_hostile_peers_never_traceback_succeed_wrongly_or_overrun():
    configs = _subset()
    outcomes = [fk.run_peer(c, wall_s=30) for c in configs]
    summary = fk.summarize(outcomes)
    assert summary['tracebacks'] == 0, summary['examples']
    assert summary['wrong_successes'] == 0, summary['examples']
    assert summary['over_deadline'] == 0, summary['examples']
    assert summary['calls'] == 3 * len(configs)
    results = {c.mode: o.calls[0].result
               for c, o in zip(configs, outcomes)}
    # the clean peer really takes the mission (and serves it back); the hostile ones never do
    assert results['clean'] == 'ok' and outcomes[0].calls[1].result == 'ok', results
    assert all(r != 'ok' for m, r in results.items()
               if m in ('stuck_at_seq', 'upload_garbage', 'never_ack', 'fail_at_seq')), results
    assert summary['max_rss_mb'] < fk.RSS_LIMIT_MB


def test_a_verify_that_misses_a_difference_is_a_wrong_success(monkeypatch):
    from dataclasses import replace

    from agwo_planner.mavlink import uploader

    real = uploader.compare_missions
    monkeypatch.setattr(uploader, 'compare_missions',
                        lambda *a, **kw: replace(real(*a, **kw), ok=True, mismatches=()))
    config = fk.PeerConfig('altered', {'ardupilot': False, 'seed': 1,
                                       'download_fault': 'altered', 'download_fault_seq': 2},
                           0.0, 5, {'timeout_s': 0.3, 'item_timeout_s': 0.3,
                                    'download_item_timeout_s': 0.1, 'retries': 2,
                                    'attempts': 2}, 0.0, 5, 1, 'altered')
    upload = fk.drive(config)[0]
    assert upload.result == 'ok' and upload.wrong_success
    assert 'item 2 back altered' in upload.error


def test_the_wall_clock_guard_stops_a_child_and_counts_it():
    stuck = next(c for c in fk.peer_configs(len(fk.MODES), 0) if c.mode == 'stuck_at_seq')
    assert fk.stated_deadlines(stuck)['upload'] > 1.5        # it would run past the alarm
    outcome = fk.run_peer(stuck, wall_s=1)
    assert outcome.timed_out and not outcome.traceback and len(outcome.calls) < 3
    assert fk.summarize([outcome])['over_60_s'] == 1
