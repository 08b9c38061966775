# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
Seeded hostile MAVLink peers and a driver running the uploader against each (issue 11).

:func:`peer_configs` draws peer configurations: one of the testkit's hostile modes
(or none) combined with random loss (inside the peer and through a :class:`LossyProxy`,
both ways), slow answers, wrong ids, duplicate ACKs, random ACK result codes, random
download counts and item corruption, plus random client timing.  :func:`run_peer` runs
``upload_mission`` (with download and compare), ``download_mission`` and
``read_vehicle_state`` against one peer on UDP loopback in a forked child with an
address-space limit and a wall-clock alarm, and classifies every call: ``ok`` (checked
against what the peer really stored and sent, else a wrong success), the name of a
MissionUploadError (an expected failure) or a traceback.  :func:`summarize` counts.
"""

from dataclasses import dataclass, field
import io
import json
import os
import resource
import signal
import time
import traceback

import numpy as np

#: Wall-clock limit of one peer's child (all three calls).
WALL_S = 60
#: Address-space limit of a child.
AS_LIMIT = 2 * 1024 ** 3
#: Peak RSS a child must stay under (the stated limit).
RSS_LIMIT_MB = 400.0
#: Slack allowed over a call's stated deadline: fixed seconds plus a fraction.
SLACK_S = 0.5
SLACK_FRACTION = 0.1
#: MAV_MISSION_RESULT codes drawn for random ACKs (0..15 plus an undefined one).
RESULT_CODES = tuple(range(16)) + (200,)
MODES = ('cooperative', 'stuck_at_seq', 'download_count', 'bad_item', 'wrong_seq',
         'garbage', 'altered', 'upload_garbage', 'mute_mission', 'count_result',
         'fail_at_seq', 'never_ack', 'silent_after_seq', 'premature_ack',
         'unsupported_frame', 'state_silent', 'boot_window', 'download_result')


@dataclass
class PeerConfig:
    """One hostile peer: FakeAutopilot arguments, proxy loss, items and client timing."""

    label: str
    peer: dict
    proxy_loss: float
    n_items: int
    timing: dict
    boot_retry_s: float
    max_count: int
    seed: int
    mode: str = 'cooperative'


@dataclass
class CallOutcome:
    """What one uploader call did."""

    call: str
    result: str                 # 'ok', a MissionUploadError result name, or 'TRACEBACK'
    error: str = ''             # exception class, or what made a success wrong
    seconds: float = 0.0
    deadline_s: float = 0.0     # the uploader's stated deadline of the call
    wrong_success: bool = False


@dataclass
class PeerOutcome:
    """What the three calls against one peer did."""

    config: PeerConfig
    calls: list = field(default_factory=list)
    seconds: float = 0.0
    max_rss_mb: float = 0.0
    exit_code: int = 0
    stderr: str = ''

    @property
    def timed_out(self):
        """Return whether the wall-clock alarm stopped the child (a hang)."""
        return self.exit_code == -signal.SIGALRM

    @property
    def traceback(self):
        """Return whether a call raised something other than a MissionUploadError."""
        if self.timed_out:
            return False
        return self.exit_code != 0 or len(self.calls) < 3 or any(
            c.result == 'TRACEBACK' for c in self.calls)


def peer_configs(n, seed):
    """
    Return ``n`` seeded hostile peer configurations.

    Parameters
    ----------
    n : int
        How many.
    seed : int
        Seed of the generator (the same seed gives the same peers).

    Returns
    -------
    list of PeerConfig
        The peers; mode ``k % len(MODES)`` for peer ``k``, so every mode is covered
        once ``n >= len(MODES)``.

    """
    rng = np.random.default_rng(seed)
    out = []
    for k in range(n):
        mode = MODES[k % len(MODES)]
        n_items = int(rng.integers(1, 13))
        ardupilot = bool(rng.random() < 0.5)
        peer = {'ardupilot': ardupilot, 'legacy_requests': bool(rng.random() < 0.5),
                'seed': int(rng.integers(0, 2 ** 31)), 'decoys': bool(rng.random() < 0.7),
                'rerequest_s': float(rng.uniform(0.05, 0.3)),
                'upload_timeout_s': float(rng.uniform(0.3, 3.0))}
        seq = int(rng.integers(0, n_items))
        if mode == 'stuck_at_seq':
            peer['stuck_at_seq'] = seq
        elif mode == 'download_count':
            peer['download_count'] = int(rng.choice([0, n_items - 1, n_items + 1,
                                                     int(rng.integers(0, 65536))]))
        elif mode in ('bad_item', 'wrong_seq', 'garbage', 'altered'):
            peer['download_fault'] = mode
            peer['download_fault_seq'] = seq
        elif mode in ('upload_garbage', 'mute_mission', 'premature_ack', 'state_silent'):
            peer[mode] = True
        elif mode in ('count_result', 'download_result'):
            peer[mode] = int(rng.choice(RESULT_CODES))
        elif mode == 'fail_at_seq':
            peer['fail_at_seq'] = seq
            peer['fail_result'] = int(rng.choice(RESULT_CODES))
        elif mode == 'never_ack':
            peer['never_ack'] = True
        elif mode == 'silent_after_seq':
            peer['silent_after_seq'] = seq
        elif mode == 'unsupported_frame':
            peer['supported_frames'] = {0}
        elif mode == 'boot_window':
            window = float(rng.uniform(0.2, 2.0))
            peer['boot_window_s'] = window
            peer['boot_nospace_s'] = float(rng.uniform(0.0, window))
        # extras, on top of any mode
        if rng.random() < 0.4:
            peer['loss'] = float(rng.uniform(0.0, 0.3))
        if rng.random() < 0.3:
            peer['reply_delay_s'] = float(rng.uniform(0.0, 0.08))
        if rng.random() < 0.3:
            peer['wrong_id_rate'] = float(rng.uniform(0.0, 0.3))
        if rng.random() < 0.3:
            peer['duplicate_ack'] = True
        if rng.random() < 0.2:
            peer['duplicate_request_at'] = int(rng.integers(0, n_items))
        proxy_loss = float(rng.uniform(0.0, 0.3)) if rng.random() < 0.4 else 0.0
        timing = {'timeout_s': float(rng.uniform(0.1, 0.3)),
                  'item_timeout_s': float(rng.uniform(0.1, 0.4)),
                  'download_item_timeout_s': float(rng.uniform(0.05, 0.2)),
                  'retries': int(rng.integers(1, 4)), 'attempts': int(rng.integers(1, 3))}
        boot_retry_s = float(rng.choice([0.0, 1.0, 2.5]))
        max_count = int(rng.choice([n_items, 50, 1000]))
        extras = sorted(set(peer) - {'ardupilot', 'legacy_requests', 'seed', 'decoys',
                                     'rerequest_s', 'upload_timeout_s'})
        label = (f'{k}: {mode} {"ardupilot" if ardupilot else "px4"} {n_items} items, '
                 f'proxy loss {proxy_loss:.2f}; ' + ', '.join(
                     f'{key}={peer[key]!r}' for key in extras))
        out.append(PeerConfig(label, peer, proxy_loss, n_items, timing, boot_retry_s,
                              max_count, int(rng.integers(0, 2 ** 31)), mode))
    return out


def mission_items(config):
    """
    Return the items uploaded to a peer (float32-exact altitudes, seq 0 the home slot).

    Parameters
    ----------
    config : PeerConfig
        The peer.

    Returns
    -------
    list of MissionItem
        ``config.n_items`` waypoints.

    """
    from agwo_planner.mavlink.items import MissionItem

    rng = np.random.default_rng(config.seed)
    lat, lon = -353630000, 1491650000
    return [MissionItem(seq=i, frame=6, command=16, lat_e7=lat + int(rng.integers(0, 50000)),
                        lon_e7=lon + int(rng.integers(0, 50000)),
                        alt_m=float(np.float32(rng.uniform(20.0, 120.0))))
            for i in range(config.n_items)]


def stated_deadlines(config):
    """
    Return the uploader's own stated deadline of each call, in seconds.

    ``upload_mission`` (target given, no clear): ``attempts`` upload attempts of
    :func:`transfer_deadline_s` plus ``boot_retry_s``, then ``attempts`` download
    attempts; ``download_mission``: ``attempts`` attempts of at most ``max_count``
    items; ``read_vehicle_state``: ``(retries + 1) * timeout_s``.

    Parameters
    ----------
    config : PeerConfig
        The peer.

    Returns
    -------
    dict
        ``{'upload': s, 'download': s, 'state': s}``.

    """
    from agwo_planner.mavlink.uploader import transfer_deadline_s

    t = config.timing
    base = {'timeout_s': t['timeout_s'], 'retries': t['retries']}
    up = t['attempts'] * transfer_deadline_s(config.n_items, item_timeout_s=t['item_timeout_s'],
                                             **base) + config.boot_retry_s
    back = t['attempts'] * transfer_deadline_s(
        config.n_items, item_timeout_s=t['download_item_timeout_s'], **base)
    down = t['attempts'] * transfer_deadline_s(
        config.max_count, item_timeout_s=t['download_item_timeout_s'], **base)
    return {'upload': up + back, 'download': down,
            'state': (t['retries'] + 1) * t['timeout_s']}


def allowed_s(deadline_s):
    """
    Return the stated deadline plus the slack the fuzz allows.

    Parameters
    ----------
    deadline_s : float
        The stated deadline.

    Returns
    -------
    float
        ``deadline_s * (1 + SLACK_FRACTION) + SLACK_S``.

    """
    return deadline_s * (1.0 + SLACK_FRACTION) + SLACK_S


def _quantized(fields):
    """Return MISSION_ITEM_INT fields as they travel (float32 parameters and altitude)."""
    return tuple(float(np.float32(fields[k])) if k.startswith('param') or k == 'z'
                 else int(fields[k]) for k in sorted(fields))


def _check_upload(result, items, peer):
    """Return why an upload_mission success is wrong, or ''."""
    if peer.mission != items:
        return 'the peer does not hold the mission sent'
    if result.comparison is None or not result.comparison.ok:
        return 'success without a matching comparison'
    fault_seq = peer.download_fault_seq
    lenient = peer.ardupilot and fault_seq == 0
    if peer.download_fault == 'altered' and fault_seq < len(items) and not lenient:
        return f'the peer sent item {fault_seq} back altered'
    if peer.download_fault in ('bad_item', 'wrong_seq', 'garbage') \
            and fault_seq < len(items):
        return f'success with download fault {peer.download_fault}'
    return ''


def _check_download(downloaded, peer, max_count):
    """Return why a download_mission success is wrong, or ''."""
    if len(downloaded) > max_count:
        return f'{len(downloaded)} items, more than max_count {max_count}'
    for seq, item in enumerate(downloaded):
        sent = peer.served.get(seq)
        if sent is None:
            return f'item {seq} was never sent by the peer'
        if _quantized(item.to_dict()) != _quantized(sent):
            return f'item {seq} differs from what the peer sent'
        if sent['x'] == 2_000_000_000:
            return f'item {seq} with latitude 200 degrees accepted'
    reported = len(peer.mission) if peer.download_count is None else peer.download_count
    if len(downloaded) != reported:
        return f'{len(downloaded)} items but the peer reported {reported}'
    return ''


def _check_state(state, peer):
    """Return why a read_vehicle_state result is wrong, or ''."""
    def same(point, ref):
        lat, lon, alt = ref
        return point is None or (round(point.lat * 1e7) == int(lat)
                                 and round(point.lon * 1e7) == int(lon)
                                 and abs(point.alt - alt) < 2e-3)

    if peer.state_silent and (state.home or state.position or state.rtl_alt_m is not None):
        return 'a silent peer produced a state'
    if not same(state.home, peer.home):
        return f'home {state.home} but the peer has {peer.home}'
    if not same(state.position, peer.position):
        return f'position {state.position} but the peer has {peer.position}'
    return ''


def _call(name, deadline_s, run, check):
    from agwo_planner.mavlink.uploader import MissionUploadError

    t0 = time.monotonic()
    try:
        value = run()
    except MissionUploadError as exc:
        return CallOutcome(name, exc.result_name or 'UNNAMED', type(exc).__name__,
                           time.monotonic() - t0, deadline_s)
    except Exception as exc:                 # noqa: B902 - a traceback is what is counted
        return CallOutcome(name, 'TRACEBACK', ''.join(
            traceback.format_exception(type(exc), exc, exc.__traceback__))[-1500:],
            time.monotonic() - t0, deadline_s)
    seconds = time.monotonic() - t0
    why = check(value)
    return CallOutcome(name, 'ok', why, seconds, deadline_s, wrong_success=bool(why))


def drive(config):
    """
    Run the three uploader calls against one peer in this process.

    Parameters
    ----------
    config : PeerConfig
        The peer.

    Returns
    -------
    list of CallOutcome
        ``upload``, ``download`` and ``state``, in that order.

    """
    from agwo_planner.mavlink import uploader
    from mavlink_testkit import FakeAutopilot, LossyProxy

    items = mission_items(config)
    deadlines = stated_deadlines(config)
    t = config.timing
    flavour = 'ardupilot' if config.peer['ardupilot'] else 'px4'
    proxy = conn = None
    with FakeAutopilot(**config.peer) as peer:
        try:
            port = peer.port
            if config.proxy_loss:
                proxy = LossyProxy(peer.port, loss=config.proxy_loss, seed=config.seed)
                proxy.start()
                port = proxy.port
            conn = uploader.connect(f'udpout:127.0.0.1:{port}')
            target = uploader.wait_heartbeat(conn, timeout_s=10.0)
            calls = [
                _call('upload', deadlines['upload'],
                      lambda: uploader.upload_mission(
                          conn, items, target=target, autopilot=flavour,
                          boot_retry_s=config.boot_retry_s, **t),
                      lambda result: _check_upload(result, items, peer)),
                _call('download', deadlines['download'],
                      lambda: uploader.download_mission(
                          conn, target=target, timeout_s=t['timeout_s'],
                          item_timeout_s=t['download_item_timeout_s'], retries=t['retries'],
                          attempts=t['attempts'], max_count=config.max_count)[0],
                      lambda downloaded: _check_download(downloaded, peer, config.max_count)),
                _call('state', deadlines['state'],
                      lambda: uploader.read_vehicle_state(
                          conn, target=target, timeout_s=t['timeout_s'],
                          retries=t['retries']),
                      lambda state: _check_state(state, peer)),
            ]
        finally:
            if conn is not None:
                conn.close()
            if proxy is not None:
                proxy.close()
    return calls


def run_peer(config, *, wall_s=WALL_S, as_limit=AS_LIMIT):
    """
    Run :func:`drive` for one peer in a forked child and return its :class:`PeerOutcome`.

    The child sets ``RLIMIT_AS`` to ``as_limit`` and a ``wall_s`` alarm (which kills it:
    a hang shows as exit code ``-SIGALRM`` and missing calls), and writes its call outcomes
    as JSON lines to a pipe.

    Parameters
    ----------
    config : PeerConfig
        The peer.
    wall_s : int
        Wall-clock limit of the child in seconds.
    as_limit : int
        Address-space limit of the child in bytes.

    Returns
    -------
    PeerOutcome
        The calls, the child's wall time, peak RSS and exit code.

    """
    read_fd, write_fd = os.pipe()
    t0 = time.monotonic()
    pid = os.fork()
    if pid == 0:                                          # child
        rc = 3
        try:
            os.close(read_fd)
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, 1)
            os.dup2(devnull, 2)
            resource.setrlimit(resource.RLIMIT_AS, (as_limit, as_limit))
            signal.signal(signal.SIGALRM, signal.SIG_DFL)     # not pytest-timeout's handler
            signal.alarm(int(wall_s))
            with io.open(write_fd, 'w', encoding='utf-8', closefd=False) as out:
                for call in drive(config):
                    out.write(json.dumps(call.__dict__) + '\n')
                    out.flush()
            rc = 0
        except BaseException:                             # noqa: B036 - report anything
            try:
                with io.open(write_fd, 'w', encoding='utf-8', closefd=False) as out:
                    out.write(json.dumps({'child_error': traceback.format_exc()[-1500:]})
                              + '\n')
            finally:
                rc = 3
        finally:
            os._exit(rc)
    os.close(write_fd)
    with io.open(read_fd, 'r', encoding='utf-8') as stream:
        lines = stream.read().splitlines()
    _, status, usage = os.wait4(pid, 0)
    outcome = PeerOutcome(config, seconds=time.monotonic() - t0,
                          max_rss_mb=usage.ru_maxrss / 1024.0,
                          exit_code=os.waitstatus_to_exitcode(status))
    for line in lines:
        doc = json.loads(line)
        if 'child_error' in doc:
            outcome.stderr = doc['child_error']
        else:
            outcome.calls.append(CallOutcome(**doc))
    return outcome


def summarize(outcomes):
    """
    Return the counts of a fuzz run as a JSON-ready dict.

    Parameters
    ----------
    outcomes : list of PeerOutcome
        What the peers did.

    Returns
    -------
    dict
        ``peers``, ``outcomes`` (per call, by result name), ``upload_by_mode`` (the
        upload's results per hostile mode), ``tracebacks``, ``over_60_s``,
        ``over_deadline`` (a call over its stated deadline plus the slack),
        ``wrong_successes``, ``max_rss_mb`` against ``rss_limit_mb``, the largest
        ratio of a call's time to its stated deadline, and examples of every problem.

    """
    by_call, by_mode = {}, {}
    over, wrong, ratios = [], [], []
    for o in outcomes:
        if o.calls:
            modes = by_mode.setdefault(o.config.mode, {})
            modes[o.calls[0].result] = modes.get(o.calls[0].result, 0) + 1
        for c in o.calls:
            names = by_call.setdefault(c.call, {})
            names[c.result] = names.get(c.result, 0) + 1
            if c.seconds > allowed_s(c.deadline_s):
                over.append((o, c))
            if c.wrong_success:
                wrong.append((o, c))
            ratios.append((c.seconds / c.deadline_s, o, c))
    tracebacks = [o for o in outcomes if o.traceback]
    slow = [o for o in outcomes if o.seconds > 60.0 or o.timed_out]
    max_rss = max((o.max_rss_mb for o in outcomes), default=0.0)
    worst = max(ratios, key=lambda r: r[0], default=None)

    def example(o, c=None):
        doc = {'peer': o.config.label, 'exit_code': o.exit_code,
               'seconds': round(o.seconds, 2)}
        if c is not None:
            doc.update({'call': c.call, 'result': c.result, 'error': c.error[-600:],
                        'call_seconds': round(c.seconds, 2),
                        'deadline_s': round(c.deadline_s, 2)})
        else:
            doc['detail'] = (o.stderr or ' | '.join(
                c.error for c in o.calls if c.result == 'TRACEBACK'))[-800:]
        return doc

    return {
        'peers': len(outcomes),
        'calls': sum(len(o.calls) for o in outcomes),
        'outcomes': by_call,
        'upload_by_mode': by_mode,
        'tracebacks': len(tracebacks),
        'over_60_s': len(slow),
        'over_deadline': len(over),
        'slack': f'stated deadline * {1 + SLACK_FRACTION:g} + {SLACK_S:g} s',
        'wrong_successes': len(wrong),
        'max_rss_mb': round(max_rss, 1),
        'rss_limit_mb': RSS_LIMIT_MB,
        'rss_under_limit': bool(max_rss < RSS_LIMIT_MB),
        'max_peer_seconds': round(max((o.seconds for o in outcomes), default=0.0), 2),
        'max_deadline_ratio': round(worst[0], 3) if worst else None,
        'max_deadline_ratio_call': f'{worst[2].call} of {worst[1].config.label}'
        if worst else None,
        'examples': {
            'tracebacks': [example(o) for o in tracebacks[:5]],
            'over_deadline': [example(o, c) for o, c in over[:5]],
            'wrong_successes': [example(o, c) for o, c in wrong[:5]],
        },
    }
