# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""``agwo bench --executor tcp://HOST:PORT``: the runs on a Dask cluster (a LocalCluster here)."""

import json
import socket
import sys

from agwo_planner.cli.bench_cmd import parse_executor
from agwo_planner.cli.main import main
from distributed import LocalCluster
import pytest

FUNCTIONS = ['bench', 'functions', '--runs', '2', '--pop', '6', '--iters', '7',
             '--algorithms', 'gwo,agwo3', '--functions', 'F1,F7,F16', '--seed', '5',
             '--no-progress']
PLAN = ['bench', 'plan', '--scenarios', 'paper', '--algorithms', 'agwo3,pso',
        '--preset', 'corrected', '--runs', '2', '--pop', '8', '--iters', '30', '--no-progress']


@pytest.fixture(scope='module')
def cluster():
    """Yield a LocalCluster of one worker process with two threads, on loopback TCP."""
    with LocalCluster(n_workers=1, threads_per_worker=2, processes=True, protocol='tcp://',
                      host='127.0.0.1', dashboard_address=':0') as local:
        yield local


def _run(argv, capsys):
    code = main(argv)
    out = capsys.readouterr()
    assert code == 0, out.err
    return out.out


def _table(stdout):
    """Return the printed table without the runtime line (which names the executor)."""
    return [line for line in stdout.splitlines() if not line.startswith('runtime ')]


def _one_line_error(argv, capsys):
    code = main(argv)
    err = capsys.readouterr().err
    assert code == 2
    assert err.startswith('agwo: error: ') and 'Traceback' not in err
    assert len(err.strip().splitlines()) == 1, err
    return err


def _on_both(argv, address, tmp_path, capsys, plot=False):
    """Run ``argv`` on the cluster at ``address``, then on a one-process pool."""
    outs, docs = [], []
    for name, where in (('dask', ['--executor', address]),
                        ('local', ['--executor', 'process', '--workers', '1'])):
        extra = ['--plot', str(tmp_path / name)] if plot else []
        outs.append(_run(argv + where + extra + ['--json', str(tmp_path / f'{name}.json')],
                         capsys))
        docs.append(json.loads((tmp_path / f'{name}.json').read_text()))
    return outs, docs


def _without_times(records):
    """Return records without wall-clock fields (they differ between any two runs)."""
    def clean(value):
        if isinstance(value, dict):
            return {k: clean(v) for k, v in value.items() if 'time' not in k}
        return value
    return [clean(r) for r in records]


def test_functions_on_the_cluster_equal_the_process_pool(cluster, tmp_path, capsys):
    port = cluster.scheduler_address.rsplit(':', 1)[1]
    (dask_out, local_out), (on_dask, local) = _on_both(
        FUNCTIONS, f'dask://127.0.0.1:{port}', tmp_path, capsys, plot=True)
    assert (f'on the Dask cluster at tcp://127.0.0.1:{port} (1 worker(s), 2 thread(s))'
            in dask_out)
    assert 'on 1 worker(s)' in local_out
    assert _table(dask_out) == _table(local_out)
    assert on_dask['executor'] == {'kind': 'dask', 'address': f'tcp://127.0.0.1:{port}',
                                   'workers': 1, 'threads': 2}
    assert local['executor'] == {'kind': 'process', 'workers': 1}
    assert len(on_dask['records']) == 6
    assert on_dask['settings'] == local['settings']
    assert on_dask['records'] == local['records']          # every run's value, bit for bit
    assert len({r['values'][0] for r in local['records']}) == 6
    figures = sorted(p.name for p in (tmp_path / 'local').iterdir())
    assert figures == ['convergence_F1.png', 'convergence_F16.png', 'convergence_F7.png']
    for name in figures:
        assert (tmp_path / 'dask' / name).read_bytes() == (tmp_path / 'local' / name).read_bytes()


def test_plan_on_the_cluster_equals_the_process_pool(cluster, tmp_path, capsys):
    (dask_out, _), (on_dask, local) = _on_both(PLAN, cluster.scheduler_address, tmp_path,
                                               capsys)
    assert f'on the Dask cluster at {cluster.scheduler_address}' in dask_out
    assert len(on_dask['runs']) == 4 and all(r['verified'] for r in on_dask['runs'])
    assert _without_times(on_dask['runs']) == _without_times(local['runs'])   # knots too
    assert _without_times(on_dask['records']) == _without_times(local['records'])
    assert on_dask['settings'] == local['settings']


def test_map_suite_on_the_cluster_equals_the_process_pool(cluster, tmp_path, capsys):
    suite = ['bench', 'plan', '--suite', 'maps', '--maps', 'occ_open', '--algorithms', 'de',
             '--runs', '2', '--pop', '8', '--iters', '5', '--no-progress']
    (dask_out, _), (on_dask, local) = _on_both(suite, cluster.scheduler_address, tmp_path,
                                               capsys)
    assert 'map suite: 1 maps' in dask_out
    assert len(on_dask['runs']) == 6                       # old default, new default, de
    assert _without_times(on_dask['runs']) == _without_times(local['runs'])
    assert _without_times(on_dask['records']) == _without_times(local['records'])


@pytest.mark.parametrize('speaks', [False, True], ids=['refused', 'silent'])
def test_an_unreachable_scheduler_exits_2_naming_address_and_timeout(speaks, capsys):
    with socket.socket() as sock:
        sock.bind(('127.0.0.1', 0))
        port = sock.getsockname()[1]
        if speaks:
            sock.listen()                   # accepts the connection, never answers Dask
        else:
            sock.close()                    # nothing listens: connection refused
        err = _one_line_error(FUNCTIONS + ['--executor', f'tcp://127.0.0.1:{port}',
                                           '--executor-timeout', '0.5'], capsys)
    assert f'cannot reach the Dask scheduler at tcp://127.0.0.1:{port} within 0.5 s' in err
    assert '--executor-timeout' in err


def test_a_scheduler_without_workers_exits_2(capsys):
    with LocalCluster(n_workers=0, processes=False, protocol='tcp://', host='127.0.0.1',
                      dashboard_address=':0') as empty:
        err = _one_line_error(FUNCTIONS + ['--executor', empty.scheduler_address,
                                           '--executor-timeout', '0.5'], capsys)
    assert f'the Dask scheduler at {empty.scheduler_address} has no worker after 0.5 s' in err


def test_workers_with_another_agwo_planner_are_refused(cluster, monkeypatch, capsys):
    import agwo_planner

    installed = agwo_planner.__version__
    monkeypatch.setattr(agwo_planner, '__version__', '9.9.9')    # this side only
    err = _one_line_error(FUNCTIONS + ['--executor', cluster.scheduler_address], capsys)
    assert (f'workers of the Dask cluster at {cluster.scheduler_address} run agwo_planner '
            f'{installed}, this command 9.9.9') in err


@pytest.mark.parametrize('value, needle', [
    ('thread', "--executor must be 'process'"),
    ('tls://127.0.0.1:8786', "--executor must be 'process'"),
    ('127.0.0.1:8786', 'tcp://HOST:PORT'),
    ('tcp://127.0.0.1', 'a Dask scheduler address is tcp://HOST:PORT'),
    ('tcp://127.0.0.1:0', 'a port in 1-65535'),
    ('dask://127.0.0.1:65536', 'a port in 1-65535'),
    ('tcp://127.0.0.1:port', 'a port in 1-65535'),
    ('tcp://:8786', 'a host name or IP address'),
    ('tcp://127.0.0.1:8786/status', 'nothing after it'),
])
def test_bad_executor_values_exit_2_with_one_line(value, needle, capsys):
    for command in (FUNCTIONS, PLAN):
        err = _one_line_error(command + ['--executor', value], capsys)
        assert needle in err and repr(value) in err


@pytest.mark.parametrize('argv, needle', [
    (['--executor', 'tcp://127.0.0.1:8786', '--workers', '2'],
     '--workers sizes the local process pool'),
    (['--executor-timeout', '0'], '--executor-timeout must be a positive number'),
    (['--executor-timeout', 'nan'], '--executor-timeout must be a positive number'),
])
def test_conflicting_options_exit_2_before_connecting(argv, needle, capsys):
    assert needle in _one_line_error(FUNCTIONS + argv, capsys)


def test_without_distributed_the_message_says_what_to_install(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, 'distributed', None)      # import distributed fails
    err = _one_line_error(PLAN + ['--executor', 'tcp://127.0.0.1:8786'], capsys)
    assert "pip install 'agwo_planner[dask]'" in err and "'dask[distributed]'" in err


def test_parse_executor_normalises_to_tcp():
    assert parse_executor('process') is None
    assert parse_executor(' Process ') is None
    assert parse_executor('dask://Head-Node:8786') == 'tcp://Head-Node:8786'
    assert parse_executor('TCP://10.0.0.2:8786') == 'tcp://10.0.0.2:8786'
    assert parse_executor('tcp://[::1]:8786') == 'tcp://[::1]:8786'
