"""Time and peak memory of ``adaptctl interactor`` and ``adaptctl analyze`` up to their limits.

The command line refuses plants above a documented size before converting the file's matrices:
``interactor`` above :data:`adaptctl.analysis.validation.MAX_STATES` states, ``analyze`` above
:data:`adaptctl.commands.analyze.MAX_STATES` (its bounded-real LMI grows steeply).  This script
runs each command in a fresh process on random stable plant files of increasing size up to the
limit, and one just above it, and prints the time of the command itself (reading the file
included, the package imports excluded) and the peak resident memory (``VmHWM`` of the
child, imports included) of each run, with the time ratio to the smallest size.

The interactor plants have a dependent leading Markov row (non-diagonal interactor); the
analyze plants are random stable 2x2 plants.

Run: ``python benchmarks/size_limits.py [--quick]`` (``--quick`` stops at a third of each
limit).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from adaptctl.analysis.validation import MAX_STATES as INTERACTOR_LIMIT  # noqa: E402
from adaptctl.commands.analyze import MAX_STATES as ANALYZE_LIMIT  # noqa: E402


def plant_file(n: int, directory: Path, seed: int = 0) -> Path:
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n)) / np.sqrt(n) - 1.5 * np.eye(n)
    B = rng.standard_normal((n, 2))
    C = rng.standard_normal((2, n))
    null = np.linalg.svd(B.T)[2][2:]
    C[1] = 1.5 * C[0] + rng.standard_normal(n - 2) @ null
    path = directory / f"plant_{n}.json"
    path.write_text(json.dumps({"A": A.tolist(), "B": B.tolist(), "C": C.tolist(), "dt": 0}))
    return path


#: The child: ``adaptctl`` in-process, then its own peak resident memory on stderr.
CHILD = """
import sys, time
from adaptctl.cli import main
start = time.perf_counter()
status = main(sys.argv[1:])
elapsed = time.perf_counter() - start
# VmHWM: this process's own peak (ru_maxrss would include the parent's peak before exec)
peak = next(int(line.split()[1]) for line in open("/proc/self/status")
            if line.startswith("VmHWM"))
sys.stderr.write(f"\\nMAXRSS_KB {peak} SECONDS {elapsed}\\n")
sys.exit(status)
"""


def run(command: str, path: Path) -> tuple[float, float, int]:
    """Time of the command after the imports (s), peak RSS of the child (MB, imports
    included) and exit status of ``adaptctl command path --json`` in a fresh process."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    start = time.perf_counter()
    proc = subprocess.run([sys.executable, "-c", CHILD, command, str(path), "--json"],
                          env=env, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - start
    last = [line.split() for line in proc.stderr.splitlines() if line.startswith("MAXRSS_KB")]
    if not last:
        return wall, float("nan"), proc.returncode
    return float(last[-1][3]), float(last[-1][1]) / 1024.0, proc.returncode


def main() -> None:
    quick = "--quick" in sys.argv
    plans = {
        "interactor": [10, 100, 300, 1000],
        "analyze": [4, 10, 20, 30],
    }
    limits = {"interactor": INTERACTOR_LIMIT, "analyze": ANALYZE_LIMIT}
    with tempfile.TemporaryDirectory() as tmp:
        for command, sizes in plans.items():
            limit = limits[command]
            sizes = [n for n in sizes if n <= limit and (not quick or n <= limit // 3)]
            sizes.append(limit + 1)
            print(f"adaptctl {command} (limit {limit} states)")
            base = None
            for n in sizes:
                path = plant_file(n, Path(tmp))
                wall, rss, status = run(command, path)
                base = base or wall
                verdict = "refused" if status == 2 else f"exit {status}"
                print(f"  n = {n:5d}: {wall:7.2f} s ({wall / base:5.1f} x n = {sizes[0]}), "
                      f"peak RSS {rss:8.1f} MB, {verdict}")
                path.unlink()


if __name__ == "__main__":
    main()
