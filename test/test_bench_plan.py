# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""The Table 5 runner, its reference optimizers (DE, CMA-ES) and ``agwo bench plan``."""

from concurrent.futures import ThreadPoolExecutor
import gc
import json
import os
from pathlib import Path
import threading

from agwo_planner.bench import planning
from agwo_planner.bench.optimizers import bench_algorithms, CmaEs, DifferentialEvolution
from agwo_planner.bench.planning import (execute_plan_task, format_plan_table, parse_entries,
                                         PlanTask, rank_sum_test, resolve_scenario,
                                         run_plan_benchmark, run_start, search_bounds)
from agwo_planner.cli.main import main
from agwo_planner.env.model import Environment, NoFlyZone
from agwo_planner.env.scenario import load_scenario, packaged_scenario_path
from agwo_planner.env.synthetic import flat_dem
from agwo_planner.optim import minimize, REGISTRY
from agwo_planner.planning.cost import Limits, PathCost
from agwo_planner.planning.encoding import PathEncoding, sample_spline
from agwo_planner.planning.planner import PlannerConfig
from agwo_planner.planning.verify import verify_path
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
DEM = 'ChrismasTerrain.tif'


@pytest.fixture(scope='module')
def threads():
    with ThreadPoolExecutor(max_workers=2) as pool:
        yield pool


@pytest.fixture(scope='module')
def small(threads):
    return run_plan_benchmark('paper', 'agwo3,pso,de,cmaes', runs=3, preset='both',
                              pop_size=12, max_iter=60, executor=threads, progress=False)


def _dem_folder():
    folders = [p for p in os.environ.get('AGWO_DATA_DIR', '').split(os.pathsep) if p]
    folders.append(str(ROOT.parent / 'shared' / 'data'))
    for folder in folders:
        if (Path(folder) / DEM).is_file():
            return folder
    pytest.skip(f'{DEM} not found in {folders} (set AGWO_DATA_DIR to its folder)')


def _shifted_sphere(X):
    return ((np.asarray(X) - 1.5) ** 2).sum(axis=1)


# ---------------------------------------------------------------------------------------
# Runner
# ---------------------------------------------------------------------------------------
def test_records_statistics_and_every_success_verified(small):
    env = load_scenario(packaged_scenario_path('paper')).environment
    keys = [r['key'] for r in small.records]
    assert keys == ['agwo3/corrected', 'agwo3/paper', 'pso/-', 'de/-', 'cmaes/-']
    for rec in small.records:
        values = [v for v in rec['values'] if v is not None]
        assert rec['runs'] == 3 and rec['successes'] == len(values)
        assert rec['success_rate'] == pytest.approx(len(values) / 3)
        assert sum(rec['failures'].values()) == 3 - len(values)
        if values:
            assert rec['mean'] == pytest.approx(np.mean(values))
            assert rec['best'] == min(values) and rec['worst'] == max(values)
        assert len(rec['curve_mean']) == 60
        assert np.all(np.diff(rec['curve_mean']) <= 1e-12)              # best-so-far
        assert rec['all_verified']
    ok = [r for r in small.runs if r['success']]
    assert len(ok) >= 6                                                  # not a vacuous check
    config = PlannerConfig(ceiling_m=3500.0)
    for run in ok:
        knots = np.asarray(run['knots'])
        path = sample_spline(knots, 0.5 * env.terrain.cell_size)
        report = verify_path(env, path, d_t_min=config.d_t_min, limits=config.limits,
                             turn_vertices=knots)
        assert report.ok and run['verified']
        assert run['fitness'] == pytest.approx(run['fuel'] + run['threat'])
        assert run['fitness'] >= np.linalg.norm([21.0, 0.0, 1.0]) * 0.999   # >= the line
        if not run['repair_rounds_used']:
            assert run['nfev'] == 12 * 60                               # the shared budget
    failed = [r for r in small.runs if not r['success']]
    assert all(r['fitness'] is None and r['code'] != 'OK' for r in failed)
    json.dumps(small.to_dict())
    text = format_plan_table(small)
    assert 'AGWO_3 (corrected)' in text and 'CMA-ES' in text and 'reference' in text


def test_every_algorithm_of_a_run_starts_from_the_same_population(small):
    first = {}
    for run in small.runs:
        first.setdefault(run['run'], set())
    recs = {r['key']: r for r in small.records}
    # iteration 1 of every algorithm evaluates the shared initial population, so the first
    # best-so-far value is the same for every entry (mean over the same runs)
    firsts = {k: r['curve_mean'][0] for k, r in recs.items()}
    assert max(firsts.values()) == pytest.approx(min(firsts.values()), rel=1e-12)
    sc = load_scenario(packaged_scenario_path('paper'))
    bounds = search_bounds(sc.environment, sc.start, sc.goal, PlannerConfig(ceiling_m=3500.0))
    a, seed_a = run_start(0, 'paper', 1, bounds, 12)
    b, seed_b = run_start(0, 'paper', 1, bounds, 12)
    c, _ = run_start(0, 'paper', 2, bounds, 12)
    np.testing.assert_array_equal(a, b)
    assert seed_a == seed_b and not np.array_equal(a, c)
    assert np.all((a >= bounds[:, 0]) & (a <= bounds[:, 1]))


def test_search_bounds_are_the_planners(monkeypatch):
    import agwo_planner.planning.planner as planner_module

    seen = []
    original = planner_module.make_optimizer

    def spy(method, bounds, **kwargs):
        seen.append(np.array(bounds))
        return original(method, bounds, **kwargs)

    monkeypatch.setattr(planner_module, 'make_optimizer', spy)
    sc = load_scenario(packaged_scenario_path('paper'))
    # the bench draws a shared initial population only for unseeded plans (route seeding
    # picks its own waypoint count and encoding)
    for config in (PlannerConfig(ceiling_m=3500.0, max_iter=2, seed=0, repair_rounds=0,
                                 seeding='none'),
                   PlannerConfig(max_iter=2, seed=0, repair_rounds=0, n_waypoints=3,
                                 seeding='none')):
        planner_module.plan(sc.environment, sc.start, sc.goal, config)
        np.testing.assert_array_equal(seen[-1], search_bounds(sc.environment, sc.start,
                                                              sc.goal, config))


def test_a_success_that_fails_reverification_is_refused(monkeypatch):
    class Bad:
        ok = False
        reason = 'injected failure'

    monkeypatch.setattr(planning, 'verify_path', lambda *a, **k: Bad())
    task = PlanTask(resolve_scenario('paper'), 'paper', 'pso', '-', 0, 0, 12, 60)
    with pytest.raises(RuntimeError, match='fails verification: injected failure'):
        execute_plan_task(task)
    monkeypatch.undo()
    assert execute_plan_task(task)['verified']


def test_rank_sum_test_ranks_failures_last():
    good, bad = [1.0, 1.1, 1.2, 1.3, 1.4, 1.5], [2.0, 2.1, 2.2, 2.3, 2.4, 2.5]
    test = rank_sum_test(good, bad)
    assert test['p'] < 0.01 and test['U'] == 0.0
    assert planning.verdict(test) == 'better'
    assert planning.verdict(rank_sum_test(bad, good)) == 'worse'
    failures = rank_sum_test([None] * 6, [5.0] * 6)                     # failures rank behind
    assert failures['p'] < 0.01 and planning.verdict(failures) == 'worse'
    assert rank_sum_test([1.0, 1.0], [1.0, 1.0])['p'] is None
    assert planning.verdict({'p': 0.2, 'U': 0.0, 'n': 6, 'n_ref': 6}) == 'similar'


def test_entries_and_temporary_registration():
    assert [e.key for e in parse_entries('agwo3,pso,DE', 'both')] == [
        'agwo3/corrected', 'agwo3/paper', 'pso/-', 'de/-']
    assert [e.key for e in parse_entries('gwo', 'paper')] == ['gwo/paper']
    assert [e.label for e in parse_entries('agwo3,cmaes', 'corrected')] == [
        'AGWO_3 (corrected)', 'CMA-ES']
    assert [e.algorithm for e in parse_entries(None)] == [
        'agwo3', 'agwo3', 'mfo', 'pso', 'gwo', 'gwo', 'eo', 'de', 'cmaes']
    assert 'de' not in REGISTRY and 'cmaes' not in REGISTRY             # only inside the block
    with bench_algorithms():
        with bench_algorithms():
            assert 'de' in REGISTRY
        assert 'cmaes' in REGISTRY
    assert 'de' not in REGISTRY
    for kwargs, match in (({'algorithms': 'nope'}, 'unknown method'),
                          ({'preset': 'both2'}, 'preset'), ({'algorithms': ','}, 'nothing')):
        with pytest.raises(ValueError, match=match):
            parse_entries(**{'algorithms': 'gwo', **kwargs})
    with pytest.raises(ValueError, match='neither a packaged scenario'):
        resolve_scenario('atlantis')
    with pytest.raises(ValueError, match='runs'):
        run_plan_benchmark('paper', 'gwo', runs=0)


# ---------------------------------------------------------------------------------------
# DE and CMA-ES as ask/tell optimizers
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize('method', ['de', 'cmaes'])
def test_reference_optimizers_keep_the_contract(method):
    bounds = [(-5.0, 5.0)] * 6
    init = np.random.default_rng(4).uniform(-5.0, 5.0, (10, 6))
    with bench_algorithms():
        a = minimize(_shifted_sphere, bounds, method=method, pop_size=10, max_iter=80, rng=3,
                     init_pop=init)
        np.random.seed(123)                   # the global state must not matter  # noqa
        b = minimize(_shifted_sphere, bounds, method=method, pop_size=10, max_iter=80, rng=3,
                     init_pop=init)
        c = minimize(_shifted_sphere, bounds, method=method, pop_size=10, max_iter=80, rng=4,
                     init_pop=init)
    assert a.nfev == 800 and a.nit == 80 and len(a.history) == 80
    assert a.fun == b.fun and np.array_equal(a.x, b.x) and a.fun != c.fun
    assert a.fun < 1e-2 and np.all(np.abs(a.x) <= 5.0)
    assert a.history[0] == pytest.approx(_shifted_sphere(init).min())   # batch 1 = init_pop


@pytest.mark.parametrize('cls', [DifferentialEvolution, CmaEs])
def test_reference_optimizers_restart_instead_of_stopping(cls):
    opt = cls([(0.0, 1.0)] * 3, pop_size=6, max_iter=400, rng=0)
    first = opt.ask()
    np.testing.assert_array_equal(first, opt.initial_population)
    opt.tell(first, np.zeros(6))
    for _ in range(399):                      # a flat objective converges immediately
        X = opt.ask()
        assert X.shape == (6, 3) and np.all((X >= 0.0) & (X <= 1.0))
        opt.tell(X, np.zeros(len(X)))
    assert opt.nit == 400 and opt.restarts >= 1


def test_de_thread_ends_with_its_optimizer():
    # count this optimizer's own thread: other tests' threads may end meanwhile
    before = set(threading.enumerate())
    opt = DifferentialEvolution([(-1.0, 1.0)] * 2, pop_size=5, max_iter=5, rng=1)
    for _ in range(5):
        X = opt.ask()
        opt.tell(X, _shifted_sphere(X))
    started = [t for t in threading.enumerate() if t not in before]
    assert [t.name for t in started] == ['agwo-bench-de']
    del opt, X
    gc.collect()
    started[0].join(timeout=5.0)
    assert not started[0].is_alive()


def test_reference_optimizers_reject_bad_options():
    with pytest.raises(ValueError, match='sigma0'):
        CmaEs([(0.0, 1.0)] * 2, pop_size=6, sigma0=2.0)
    with pytest.raises(ValueError, match='pop_size'):
        DifferentialEvolution([(0.0, 1.0)] * 2, pop_size=4)


# ---------------------------------------------------------------------------------------
# Scenarios and the search guard of the path cost
# ---------------------------------------------------------------------------------------
def _flat_cost(no_fly=(), ceiling_m=None):
    env = Environment.from_dem(flat_dem((21, 41), 100.0), no_fly=no_fly)
    start, goal = np.array([0.0, 1000.0, 100.0]), np.array([4000.0, 1000.0, 100.0])
    encoding = PathEncoding.build('stations', start, goal, 4, env.extent, (10.0, 400.0))
    return env, PathCost(env, encoding, PlannerConfig().weights, 10.0, 300.0, n_samples=64,
                         search_margin_m=15.0, limits=Limits(ceiling_m=ceiling_m))


def test_search_keeps_a_margin_from_ceiling_and_no_fly_zones():
    _, cost = _flat_cost([NoFlyZone(2000.0, 1000.0, 300.0, 50.0, 250.0),
                          NoFlyZone(120.0, 1000.0, 100.0)])
    np.testing.assert_allclose(cost._nofly[0], [2000.0, 1000.0, np.hypot(300.0, cost.guard_radius)
                                                + 15.0, 35.0, 265.0])
    assert cost._nofly[1, 2] == pytest.approx(120.0)       # never swallows the start
    env, cost = _flat_cost(ceiling_m=300.0)
    assert cost.params[-1] == 285.0                        # the ceiling, 15 m lower
    # a path that peaks 5 m under the ceiling is penalised in the search though it verifies
    lateral = [500.0, 500.0, 500.0, 500.0]
    high = np.array(lateral + [280.0] * 4)
    low = np.array(lateral + [250.0] * 4)
    assert cost.breakdown(high[None])[0, 3] > 0.0
    assert cost.breakdown(low[None])[0, 3] == 0.0
    knots = cost.encoding.decode(high[None])[0]
    path = sample_spline(knots, 50.0)
    assert verify_path(env, path, d_t_min=10.0, limits=Limits(ceiling_m=300.0)).ok


def test_christmas_threats_shape_the_path(monkeypatch):
    monkeypatch.setenv('AGWO_DATA_DIR', _dem_folder())
    planning.cached_scenario.cache_clear()
    sc = load_scenario(packaged_scenario_path('christmas'))
    assert all(c.apex_z > sc.limits['ceiling_m'] for c in sc.environment.cones)
    task = PlanTask(resolve_scenario('christmas'), 'christmas', 'pso', '-', 0, 0, 30, 300)
    run = execute_plan_task(task)
    straight_km = np.linalg.norm(sc.goal - sc.start) / 1000.0
    assert run['success'] and run['verified']
    assert run['length_m'] / 1000.0 > straight_km + 0.1   # the threats force a detour
    assert run['fitness'] > straight_km + 0.1
    planning.cached_scenario.cache_clear()


# ---------------------------------------------------------------------------------------
# CLI
# ---------------------------------------------------------------------------------------
def test_cli_writes_json_and_figures(tmp_path, capsys):
    out = tmp_path / 'plan.json'
    rc = main(['bench', 'plan', '--scenarios', 'paper', '--algorithms', 'agwo3,pso',
               '--preset', 'corrected', '--runs', '2', '--pop', '8', '--iters', '30',
               '--workers', '1', '--json', str(out), '--plot', str(tmp_path / 'figs'),
               '--no-progress'])
    captured = capsys.readouterr()
    assert rc == 0
    assert 'scenario paper: 2 runs, pop 8, 30 iterations (240 evaluations)' in captured.out
    assert 'load average' in captured.out
    data = json.loads(out.read_text())
    assert data['settings']['entries'] == ['agwo3/corrected', 'pso/-']
    assert len(data['runs']) == 4 and all('history' not in r for r in data['runs'])
    assert data['machine']['start']['cpu_count'] == os.cpu_count()
    assert sorted(p.name for p in (tmp_path / 'figs').iterdir()) == [
        'plan_paper_3d.png', 'plan_paper_convergence.png', 'plan_paper_top.png']


@pytest.mark.parametrize('argv, needle', [
    (['--scenarios', 'atlantis'], 'neither a packaged scenario'),
    (['--algorithms', 'nope'], 'unknown method'),
    (['--runs', '0'], 'runs must be >= 1'),
    (['--workers', '0'], '--workers must be >= 1'),
])
def test_cli_bad_input_exits_2_with_one_line(argv, needle, capsys):
    assert main(['bench', 'plan', '--no-progress'] + argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0]
