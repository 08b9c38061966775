# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""A fast seeded subset of scripts/fuzz_inputs.py: no traceback, no hang, no wrong success."""

import os

from agwo_planner.bench import fuzz
import pytest

pytestmark = pytest.mark.skipif(not hasattr(os, 'fork'), reason='needs os.fork')


@pytest.fixture(scope='module', autouse=True)
def _warm():
    assert fuzz.warm_up()           # forked children then start with the planner compiled


def _check(outcomes):
    summary = fuzz.summarize(outcomes)
    assert summary['tracebacks'] == 0, summary['examples']
    assert summary['over_60_s'] == 0, summary['examples']
    assert summary['wrong_successes'] == 0, summary['examples']
    assert summary['multi_line_errors'] == 0, summary['examples']
    assert summary['unexpected_exit_codes'] == 0, summary['examples']
    assert summary['max_rss_mb'] < 2048, summary
    return summary


def test_fuzz_scenarios_subset(tmp_path):
    cases = fuzz.scenario_cases(32, 123, tmp_path)
    assert [c.label for c in cases] == [c.label for c in fuzz.scenario_cases(32, 123, tmp_path)]
    summary = _check([fuzz.run_case(c, timeout_s=60) for c in cases])
    assert summary['inputs'] == 32
    assert summary['exit_codes'].get('2', 0) >= 1


def test_fuzz_rasters_one_of_each_kind(tmp_path):
    cases = fuzz.raster_cases(27, 7, tmp_path)
    assert len({c.label for c in cases}) >= 25
    summary = _check([fuzz.run_case(c, timeout_s=60) for c in cases])
    assert summary['exit_codes'].get('2', 0) >= 10        # corrupt, huge, degenerate ...
    assert summary['exit_codes'].get('0', 0) >= 1         # and the good ones plan


def test_fuzz_cli_cases(tmp_path):
    cases = [c for c in fuzz.cli_cases(tmp_path) if c.label != 'goal z 1e6']
    outcomes = [fuzz.run_case(c, timeout_s=60) for c in cases]
    _check(outcomes)
    assert all(o.rc == 2 for o in outcomes), [(o.case.label, o.rc) for o in outcomes]
    assert not (tmp_path / 'no').exists() and not (tmp_path / 'n').exists()
