"""Suite-wide hooks: the fuzz campaign's count of bad inputs.

Every test item marked ``@pytest.mark.fuzz("category")`` is one bad input (one explicit,
parametrized case; hypothesis-generated inputs are not counted). At the end of the run the
terminal summary states how many such items ran, in how many categories, and the count per
category, e.g. ``fuzz: 412 bad inputs in 8 categories``.
"""

from __future__ import annotations

from collections import Counter

import pytest

_FUZZ_KEY = pytest.StashKey[Counter]()
_CATEGORY = pytest.StashKey[dict]()


def pytest_configure(config: pytest.Config) -> None:
    config.stash[_FUZZ_KEY] = Counter()
    config.stash[_CATEGORY] = {}


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    categories = config.stash[_CATEGORY]
    for item in items:
        marker = item.get_closest_marker("fuzz")
        if marker is not None:
            if len(marker.args) != 1 or not isinstance(marker.args[0], str):
                raise pytest.UsageError(f"{item.nodeid}: use @pytest.mark.fuzz('category')")
            categories[item.nodeid] = marker.args[0]


def pytest_runtest_logreport(report: pytest.TestReport) -> None:
    # counted once per item that ran: its call phase (passed, failed or xfailed)
    if report.when != "call":
        return
    config = _config
    if config is None:
        return
    category = config.stash[_CATEGORY].get(report.nodeid)
    if category is not None:
        config.stash[_FUZZ_KEY][category] += 1


_config: pytest.Config | None = None


@pytest.hookimpl(tryfirst=True)
def pytest_sessionstart(session: pytest.Session) -> None:
    global _config
    _config = session.config


def pytest_terminal_summary(terminalreporter, exitstatus: int, config: pytest.Config) -> None:
    counts = config.stash.get(_FUZZ_KEY, Counter())
    if not counts:
        return
    terminalreporter.write_line(
        f"fuzz: {sum(counts.values())} bad inputs in {len(counts)} categories")
    for category, n in sorted(counts.items()):
        terminalreporter.write_line(f"  {category}: {n}")
