"""Suite-wide hooks: the fuzz campaign's count of bad inputs.

Every test item marked ``@pytest.mark.fuzz("category")`` is one bad input (one explicit,
parametrized case; hypothesis-generated inputs are not counted). At the end of the run the
terminal summary states how many such items ran (passed, failed or xfailed), in how many
categories, and the count per category, e.g. ``fuzz: 779 bad inputs in 8 categories``.
"""

from __future__ import annotations

from collections import Counter

import pytest


class FuzzCount:
    """Counts the fuzz items that ran, from their reports (so it also works under pytest-xdist,
    whose workers send every report, with its ``user_properties``, to the controller)."""

    def __init__(self) -> None:
        self.counts: Counter = Counter()

    def pytest_runtest_logreport(self, report: pytest.TestReport) -> None:
        if report.when == "call":                     # the item ran (its setup succeeded)
            for key, category in report.user_properties:
                if key == "fuzz":
                    self.counts[category] += 1

    def pytest_terminal_summary(self, terminalreporter) -> None:
        if not self.counts:
            return
        terminalreporter.write_line(
            f"fuzz: {sum(self.counts.values())} bad inputs in {len(self.counts)} categories")
        for category, n in sorted(self.counts.items()):
            terminalreporter.write_line(f"  {category}: {n}")


def pytest_configure(config: pytest.Config) -> None:
    config.pluginmanager.register(FuzzCount(), "fuzz-count")


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    for item in items:
        marker = item.get_closest_marker("fuzz")
        if marker is None:
            continue
        if len(marker.args) != 1 or not isinstance(marker.args[0], str):
            raise pytest.UsageError(f"{item.nodeid}: use @pytest.mark.fuzz('category')")
        item.user_properties.append(("fuzz", marker.args[0]))
