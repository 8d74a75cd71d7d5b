"""The table's statistics cache: one standard evaluation per scenario value, shared."""

from __future__ import annotations

import pytest

from planner_gui.core.cost import BidInputs
from planner_gui.core.evaluation import DEFAULT_RESOLUTION
from planner_gui.project import table
from planner_gui.project.scenario import Scenario


def test_a_scenario_is_evaluated_once_for_the_columns_and_the_statistics(monkeypatch):
    calls = []
    real = table.evaluate
    monkeypatch.setattr(table, "evaluate", lambda s, n: calls.append(n) or real(s, n))
    cache = table.SummaryCache()
    scenario = Scenario.create()
    summary = cache.summary(scenario, BidInputs())
    statistics = cache.statistics(scenario)
    assert calls == [DEFAULT_RESOLUTION]
    assert cache.statistics(Scenario.create()) is statistics  # equal values share the entry
    assert summary.mean_sigma_z_m == pytest.approx(216.0, rel=0.01)  # Figure 4, realistic
    cache.summary(scenario.with_changes(altitude_m=9_000), BidInputs())
    assert calls == [DEFAULT_RESOLUTION, DEFAULT_RESOLUTION]


def test_old_evaluations_are_let_go():
    cache = table.SummaryCache(evaluations=2)
    first = cache.statistics(Scenario.create(altitude_m=10_000))
    cache.statistics(Scenario.create(altitude_m=11_000))
    cache.statistics(Scenario.create(altitude_m=12_000))
    assert cache.statistics(Scenario.create(altitude_m=10_000)) is not first
