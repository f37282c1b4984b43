"""Suite-wide hooks: the fuzz campaign's count of bad inputs.

Every test item marked ``@pytest.mark.fuzz("category")`` is one bad input (one explicit,
parametrized case; hypothesis-generated inputs are not counted). At the end of the run the
terminal summary states how many such items ran (passed, failed or xfailed), in how many
categories, and the count per category, e.g. ``fuzz: 779 bad inputs in 8 categories``.
"""

from __future__ import annotations

from collections import Counter

import pytest

_COUNTS = pytest.StashKey[Counter]()


def pytest_configure(config: pytest.Config) -> None:
    config.stash[_COUNTS] = Counter()


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    for item in items:
        marker = item.get_closest_marker("fuzz")
        if marker is not None and (len(marker.args) != 1 or not isinstance(marker.args[0], str)):
            raise pytest.UsageError(f"{item.nodeid}: use @pytest.mark.fuzz('category')")


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo):
    yield
    if call.when == "call":                       # the item ran (its setup succeeded)
        marker = item.get_closest_marker("fuzz")
        if marker is not None:
            item.config.stash[_COUNTS][marker.args[0]] += 1


def pytest_terminal_summary(terminalreporter, exitstatus: int, config: pytest.Config) -> None:
    counts = config.stash.get(_COUNTS, Counter())
    if not counts:
        return
    terminalreporter.write_line(
        f"fuzz: {sum(counts.values())} bad inputs in {len(counts)} categories")
    for category, n in sorted(counts.items()):
        terminalreporter.write_line(f"  {category}: {n}")
