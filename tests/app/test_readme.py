"""The README's block-diagram example is the tested script ``examples/aircraft_mrac.py``."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_readme_opens_with_the_two_commands():
    text = (ROOT / "README.md").read_text()
    first_block = re.search(r"```sh\n(.*?)```", text, re.S).group(1)
    assert first_block.splitlines()[0].startswith("make demo")
    assert first_block.splitlines()[1].startswith("make test")


def test_readme_example_is_the_example_script():
    text = (ROOT / "README.md").read_text()
    block = re.search(r"```python\n(.*?)```", text, re.S).group(1)
    script = (ROOT / "examples" / "aircraft_mrac.py").read_text()
    body = script.split('"""', 2)[2].lstrip("\n")
    assert block == body


def test_readme_names_every_scenario():
    from adaptctl.scenarios import scenarios

    text = (ROOT / "README.md").read_text()
    for name in scenarios():
        assert f"`{name}`" in text
