"""The HTML report: machinery on a small registry of its own, then the real reference scenarios."""

from __future__ import annotations

import fcntl
import json
import math
import os
import pty
import shutil
import signal
import struct
import subprocess
import sys
import termios
import textwrap
import time
import warnings
import zlib
from html.parser import HTMLParser
from pathlib import Path

import control
import numpy as np
import pytest

import adaptctl.scenarios as registry
from adaptctl.analysis.errors import ReportError
from adaptctl.cli import main
from adaptctl.report import render_report, run_scenario, scenario_options
from adaptctl.scenarios import Scenario, ScenarioResult

ROOT = Path(__file__).resolve().parents[2]
SHORT_T_FINAL = 1.0
#: Scenarios whose events need a longer short horizon (the robot's disturbance starts at 2 s).
SHORT_T_FINAL_FOR = {"robot-add": 2.5}


#: Options that keep the quick report quick (the sweep has its own tests in the scenario's).
SHORT_OPTIONS_FOR = {"robot-add": {"gamma_sweep": False}}


def short_horizons() -> dict[str, dict[str, float]]:
    """Per-scenario ``t_final`` overrides for a quick report of the whole registry."""
    return {name: {"t_final": SHORT_T_FINAL_FOR.get(name, SHORT_T_FINAL),
                   **SHORT_OPTIONS_FOR.get(name, {})}
            for name in registry.scenarios()}

# --------------------------------------------------------------------------------------------
# independent checkers: PNG structure and the page's links


PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_CHANNELS = {0: 1, 2: 3, 3: 1, 4: 2, 6: 4}


def png_size(path: Path) -> tuple[int, int]:
    """Validate a PNG with the standard library only and return ``(width, height)``.

    Checks the signature, that IHDR comes first with legal fields, every chunk's CRC, that the
    file ends with IEND, and that the inflated IDAT stream has exactly the bytes the header
    implies (one filter byte per row).
    """
    data = Path(path).read_bytes()
    assert data[:8] == PNG_SIGNATURE, f"{path}: not a PNG signature"
    pos, chunks, idat = 8, [], b""
    while pos < len(data):
        assert pos + 12 <= len(data), f"{path}: truncated chunk at byte {pos}"
        length, ctype = struct.unpack(">I4s", data[pos:pos + 8])
        assert pos + 12 + length <= len(data), f"{path}: truncated {ctype!r} chunk"
        body = data[pos + 8:pos + 8 + length]
        (crc,) = struct.unpack(">I", data[pos + 8 + length:pos + 12 + length])
        assert zlib.crc32(ctype + body) == crc, f"{path}: bad CRC in {ctype!r}"
        chunks.append((ctype, body))
        if ctype == b"IDAT":
            idat += body
        pos += 12 + length
    assert chunks[0][0] == b"IHDR" and len(chunks[0][1]) == 13, f"{path}: IHDR is not first"
    assert chunks[-1][0] == b"IEND", f"{path}: no IEND at the end"
    width, height, depth, color, comp, filt, interlace = struct.unpack(">IIBBBBB", chunks[0][1])
    assert width > 0 and height > 0
    assert color in _CHANNELS and depth in (1, 2, 4, 8, 16)
    assert (comp, filt, interlace) in {(0, 0, 0), (0, 0, 1)}
    if interlace == 0:
        row_bytes = math.ceil(width * _CHANNELS[color] * depth / 8)
        assert len(zlib.decompress(idat)) == height * (1 + row_bytes), f"{path}: bad image data"
    return width, height


class _Links(HTMLParser):
    """Collects tags, image sources, hrefs and ids of an HTML page."""

    def __init__(self) -> None:
        super().__init__()
        self.tags: list[str] = []
        self.images: list[str] = []
        self.hrefs: list[str] = []
        self.ids: set[str] = set()
        self.text: list[str] = []

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        self.tags.append(tag)
        if tag == "img":
            self.images.append(attrs["src"])
        if "href" in attrs:
            self.hrefs.append(attrs["href"])
        if "id" in attrs:
            self.ids.add(attrs["id"])

    def handle_data(self, data):
        self.text.append(data)


def parse_page(path: Path) -> _Links:
    links = _Links()
    links.feed(path.read_text(encoding="utf-8"))
    return links


def check_self_contained(outdir: Path) -> _Links:
    """Every image and link is a relative file that exists (images valid PNGs); no network."""
    page = parse_page(outdir / "index.html")
    assert "script" not in page.tags and "link" not in page.tags and "iframe" not in page.tags
    for src in page.images:
        assert "://" not in src and not src.startswith(("/", "data:")), src
        png_size(outdir / src)
    for href in page.hrefs:
        if href.startswith("#"):
            assert href[1:] in page.ids, f"dangling anchor {href}"
        else:
            assert "://" not in href and not href.startswith("/"), href
            assert (outdir / href).is_file(), f"link to missing file {href}"
    return page


def test_png_checker_rejects_damaged_files(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(2, 1), dpi=50)
    ax.plot([0, 1], [1, 0])
    good = tmp_path / "good.png"
    fig.savefig(good)
    plt.close(fig)
    assert png_size(good) == (100, 50)
    data = bytearray(good.read_bytes())
    data[40] ^= 0xFF
    bad = tmp_path / "bad.png"
    bad.write_bytes(bytes(data))
    with pytest.raises(AssertionError):
        png_size(bad)
    (tmp_path / "short.png").write_bytes(bytes(good.read_bytes()[:-20]))
    with pytest.raises(AssertionError):
        png_size(tmp_path / "short.png")


# --------------------------------------------------------------------------------------------
# a registry of small scenarios of the tests' own


def _lag_run(t_final: float = 5.0, tau: float = 0.5, gain: float = 2.0) -> ScenarioResult:
    """Step response of gain / (tau s + 1), simulated with python-control."""
    sys_ = control.ss(control.tf([gain], [tau, 1.0]))
    timepts = np.linspace(0.0, t_final, 101)
    y = control.step_response(sys_, timepts).outputs
    metrics = {
        "scenario": "lag",
        "t_final": t_final,
        "y_final": float(y[-1]),
        "A": np.asarray(sys_.A),  # numpy in the metrics is converted for JSON
        "designs": {
            "simulated": {"y_end": float(y[-1]), "rms": float(np.sqrt(np.mean(y**2)))},
            "analytic": {"y_end": gain * (1.0 - math.exp(-t_final / tau))},
        },
        "inputs": ["r"],
    }

    def plot(outdir: Path) -> list[Path]:
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(3, 2), dpi=60)
        ax.plot(timepts, y)
        ax.set_xlabel("t [s]")
        path = outdir / "step_response.png"
        fig.savefig(path)
        return [path]

    return ScenarioResult(metrics, f"lag step, y({t_final:g}) = {y[-1]:.4f}", plot)


def _static_run(size: int = 2) -> ScenarioResult:
    cases = {name: {"n": n, "checks": {"trace_error": float(np.trace(np.eye(n)) - n)}}
             for name, n in (("small", 1), ("large", size))}
    return ScenarioResult({"scenario": "static", "identity": np.eye(size).tolist(),
                           "ok": True, "cases": cases}, "identity")


def _broken_run(t_final: float = 1.0) -> ScenarioResult:
    warnings.warn("negative gain requested", RuntimeWarning, stacklevel=1)
    raise ValueError(f"gain must be positive, got -1 (t_final={t_final})")


def _missing_plot_run(t_final: float = 1.0) -> ScenarioResult:
    return ScenarioResult({"scenario": "missing-plot"}, "",
                          plot=lambda outdir: [outdir / "never_written.png"])


def _static_arguments(parser) -> None:
    parser.add_argument("--size", type=int, default=3)


TINY = {
    s.name: s
    for s in [
        Scenario("lag", "first-order lag step response", _lag_run,
                 report_options={"t_final": 4.0, "tau": 0.25}, papers="Test lag, eq. (1)",
                 order=1),
        Scenario("static", "a static computation", _static_run, add_arguments=_static_arguments,
                 papers="Test identity, eq. (2)", order=2),
        Scenario("broken", "a scenario that raises", _broken_run, order=3),
        Scenario("missing-plot", "a plot function that writes nothing", _missing_plot_run,
                 order=4),
    ]
}


@pytest.fixture
def tiny(monkeypatch):
    """The registry holds just TINY (also for ``adaptctl run``, which binds the name itself)."""
    import adaptctl.commands.run as run_command

    def fake():
        return dict(TINY)

    monkeypatch.setattr(registry, "scenarios", fake)
    monkeypatch.setattr(run_command, "scenarios", fake)
    return TINY


def test_scenario_options_layering(tiny):
    assert scenario_options(tiny["lag"]) == {"t_final": 4.0, "tau": 0.25}
    assert scenario_options(tiny["lag"], t_final=0.5, overrides={"gain": 3.0}) == {
        "t_final": 0.5, "tau": 0.25, "gain": 3.0}
    # the defaults of the scenario's own options are passed, as `adaptctl run` does;
    # a run without a horizon gets none
    assert scenario_options(tiny["static"], t_final=0.5) == {"size": 3}
    for bad in (0.0, -1.0, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="t_final"):
            scenario_options(tiny["lag"], t_final=bad)


def test_relative_report_directory(tiny, tmp_path, monkeypatch):
    # `make demo` passes a relative directory; plot functions return paths built from it
    monkeypatch.chdir(tmp_path)
    report = render_report("report", t_final=1.0, names=["lag"], progress=False)
    assert report.ok, [r.error for r in report.records]
    assert (tmp_path / "report" / "lag" / "step_response.png").is_file()
    data = json.loads((tmp_path / "report" / "metrics.json").read_text())
    assert data["scenarios"]["lag"]["plots"] == ["lag/step_response.png"]


def test_tiny_report(tiny, tmp_path):
    report = render_report(tmp_path, t_final=2.0, options={"lag": {"gain": 3.0}},
                           progress=False)
    status = {r.name: r.status for r in report.records}
    assert status == {"lag": "ok", "static": "ok", "broken": "failed", "missing-plot": "failed"}
    assert not report.ok
    broken = next(r for r in report.records if r.name == "broken")
    assert broken.error == "ValueError: gain must be positive, got -1 (t_final=2.0)"
    assert broken.warnings == ["RuntimeWarning: negative gain requested"]
    missing = next(r for r in report.records if r.name == "missing-plot")
    assert "FileNotFoundError" in missing.error and "never_written.png" in missing.error

    # metrics.json: the --json payload of each scenario, with the options used
    data = json.loads((tmp_path / "metrics.json").read_text())
    assert set(data) >= {"generated", "versions", "t_final", "scenarios"}
    assert list(data["scenarios"]) == ["lag", "static", "broken", "missing-plot"]
    lag = data["scenarios"]["lag"]
    assert lag["options"] == {"t_final": 2.0, "tau": 0.25, "gain": 3.0}
    direct = _lag_run(t_final=2.0, tau=0.25, gain=3.0).metrics
    assert lag["metrics"]["y_final"] == pytest.approx(direct["y_final"], rel=1e-12)
    assert lag["metrics"]["A"] == direct["A"].tolist()
    # the simulated step matches the analytic one (independent evidence that options arrived)
    assert lag["metrics"]["y_final"] == pytest.approx(3.0 * (1 - math.exp(-2.0 / 0.25)),
                                                      rel=1e-3)
    assert lag["plots"] == ["lag/step_response.png"]
    assert data["scenarios"]["static"]["metrics"]["identity"] == np.eye(3).tolist()
    assert data["scenarios"]["static"]["plots"] == []
    assert data["scenarios"]["broken"]["metrics"] is None
    assert data["scenarios"]["broken"]["error"].startswith("ValueError: gain must be positive")

    page = check_self_contained(tmp_path)
    assert page.images == ["lag/step_response.png"]
    assert {"lag", "static", "broken", "missing-plot"} <= page.ids
    html = (tmp_path / "index.html").read_text()
    text = " ".join(page.text)
    assert "gain must be positive, got -1" in text
    assert "RuntimeWarning: negative gain requested" in text
    assert "Test lag, eq. (1)" in text and "Test identity, eq. (2)" in text
    assert "2 of 4 scenarios failed" in text
    # records render as a grid (a row per design), matrices as matrices
    assert "<th>simulated</th>" in html and "<th>analytic</th>" in html and "<th>y_end</th>" in html
    assert html.count('<table class="matrix">') == 2  # A of the lag, identity of the static
    # nested cases side by side: a column per case, a row per dotted metric
    assert "<th>small</th><th>large</th>" in html and "<th>checks.trace_error</th>" in html


def test_only_and_unknown_names(tiny, tmp_path):
    report = render_report(tmp_path, names=["static"], progress=False)
    assert [r.name for r in report.records] == ["static"] and report.ok
    assert list(json.loads((tmp_path / "metrics.json").read_text())["scenarios"]) == ["static"]
    with pytest.raises(ValueError, match="unknown scenario 'nope'"):
        render_report(tmp_path, names=["nope"], progress=False)
    with pytest.raises(ValueError, match="not run: lag"):
        render_report(tmp_path, names=["static"], options={"lag": {"tau": 1.0}},
                      progress=False)


def test_explicit_scenarios_bypass_the_registry(monkeypatch, tmp_path):
    def no_registry():
        raise AssertionError("the registry must not be consulted")

    monkeypatch.setattr(registry, "scenarios", no_registry)
    report = render_report(tmp_path, scenarios={"lag": TINY["lag"]}, progress=False)
    assert [r.name for r in report.records] == ["lag"] and report.ok
    assert report.records[0].options == {"t_final": 4.0, "tau": 0.25}
    check_self_contained(tmp_path)


def test_run_scenario_records_plot_failure(tmp_path):
    def bad_plot(outdir):
        raise RuntimeError("no display")

    s = Scenario("p", "plot raises", lambda: ScenarioResult({"scenario": "p", "x": 1}, "x",
                                                            bad_plot))
    record = run_scenario(s, tmp_path, {})
    assert record.status == "failed" and record.error == "RuntimeError: no display"
    assert record.metrics == {"scenario": "p", "x": 1}


def test_cli_report_exit_status(tiny, tmp_path, capsys):
    assert main(["report", str(tmp_path / "all"), "--t-final", "1"]) == 1
    out = capsys.readouterr().out
    assert "scenario broken failed: ValueError: gain must be positive" in out
    assert "2 of 4 scenarios ok" in out
    assert main(["report", str(tmp_path / "ok"), "--only", "lag", "static"]) == 0
    out = capsys.readouterr()
    assert "report written to" in out.out and str(tmp_path / "ok" / "index.html") in out.out
    assert out.err == ""  # not a terminal: no progress bar
    check_self_contained(tmp_path / "ok")


def test_progress_bar_forced(tiny, tmp_path, capsys):
    render_report(tmp_path, names=["lag", "static"], progress=True)
    err = capsys.readouterr().err
    assert "scenarios" in err and "2/2" in err


_SUBPROCESS_SCRIPT = textwrap.dedent("""
    import sys
    import adaptctl.scenarios as registry
    from adaptctl.scenarios import Scenario, ScenarioResult
    from adaptctl.cli import main
    one = Scenario("one", "one scenario", lambda t_final=1.0: ScenarioResult(
        {"scenario": "one", "t_final": t_final}, "done"))
    registry.scenarios = lambda: {"one": one}
    sys.exit(main(["report", sys.argv[1]]))
""")


def test_progress_bar_on_terminal_only(tmp_path):
    cmd = [sys.executable, "-c", _SUBPROCESS_SCRIPT]
    env = {**os.environ, "COLUMNS": "100"}
    piped = subprocess.run(cmd + [str(tmp_path / "piped")], capture_output=True, text=True,
                           cwd=ROOT, env=env, timeout=120)
    assert piped.returncode == 0, piped.stderr
    assert piped.stderr == "" and "1/1" not in piped.stdout
    # on a pseudo-terminal the bar appears
    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))
    proc = subprocess.Popen(cmd + [str(tmp_path / "tty")], stdout=slave, stderr=slave,
                            stdin=subprocess.DEVNULL, cwd=ROOT, env=env)
    os.close(slave)
    chunks = []
    while True:
        try:
            chunk = os.read(master, 4096)
        except OSError:  # EIO once the child has closed the terminal
            break
        if not chunk:
            break
        chunks.append(chunk)
    os.close(master)
    assert proc.wait(timeout=120) == 0
    screen = b"".join(chunks).decode(errors="replace")
    assert "scenarios" in screen and "1/1" in screen and "report written to" in screen
    assert json.loads((tmp_path / "tty" / "metrics.json").read_text())["scenarios"]["one"][
        "metrics"] == {"scenario": "one", "t_final": 1.0}


# --------------------------------------------------------------------------------------------
# the real reference scenarios, short horizons


@pytest.fixture(scope="module")
def reference_report(tmp_path_factory):
    outdir = tmp_path_factory.mktemp("report")
    return render_report(outdir, options=short_horizons(), progress=False)


def test_reference_report(reference_report):
    names = list(registry.scenarios())
    assert names, "no reference scenario registered"
    report = reference_report
    outdir = report.outdir
    assert [r.name for r in report.records] == names
    failed = {r.name: r.error for r in report.failed}
    assert not failed, failed

    data = json.loads(report.metrics_path.read_text())
    assert data["t_final"] is None  # no global override: per-scenario horizons
    assert list(data["scenarios"]) == names
    for name, entry in data["scenarios"].items():
        assert set(entry) >= {"status", "summary", "papers", "options", "metrics", "plots",
                              "error", "warnings", "seconds"}
        assert entry["status"] == "ok" and entry["error"] is None
        assert entry["metrics"]["scenario"] == name
        assert entry["papers"], f"{name} names no paper equations"
        if "t_final" in entry["options"]:
            assert entry["options"]["t_final"] == short_horizons()[name]["t_final"]
        for rel in entry["plots"]:
            assert rel.startswith(f"{name}/") and rel.endswith(".png")

    page = check_self_contained(outdir)
    linked = sorted(page.images)
    assert linked == sorted(p for e in data["scenarios"].values() for p in e["plots"])
    assert linked, "the reference report has no figures"
    assert set(names) <= page.ids
    text = " ".join(page.text)
    for record in report.records:
        assert record.papers in text


def test_metrics_json_is_the_run_json_output(reference_report, capsys):
    """metrics.json holds exactly what ``adaptctl run NAME --json`` prints for the same options."""
    record = next(r for r in reference_report.records if r.name == "interactor")
    argv = ["run", "interactor", "--json"]
    if "t_final" in record.options:
        argv += ["--t-final", str(record.options["t_final"])]
    assert main(argv) == 0
    printed = json.loads(capsys.readouterr().out)
    stored = json.loads(reference_report.metrics_path.read_text())["scenarios"]["interactor"]
    assert stored["metrics"] == printed


def _chromium_image_check(outdir: Path, tmp_path: Path, dump_dom) -> dict:
    """Load index.html in headless Chromium; return the images' load state as the browser saw it.

    A harness page in the report directory frames index.html and, once the frame has loaded
    (all images settled), writes which images have no decoded pixels into its own DOM, which
    ``--dump-dom`` prints.
    """
    harness = outdir / "_image_check.html"
    harness.write_text(textwrap.dedent("""\
        <!DOCTYPE html><html><body>
        <iframe id="f" src="index.html" style="width:1200px;height:900px"></iframe>
        <script>
        document.getElementById("f").addEventListener("load", function () {
          var imgs = Array.from(this.contentDocument.images);
          var out = document.createElement("pre");
          out.id = "result";
          out.textContent = JSON.stringify({
            count: imgs.length,
            broken: imgs.filter(function (i) { return !(i.complete && i.naturalWidth > 0); })
                        .map(function (i) { return i.getAttribute("src"); })
          });
          document.body.appendChild(out);
        });
        </script></body></html>
        """))
    stdout = dump_dom(harness, tmp_path / "profile", 20000)
    result = {}

    class _Result(HTMLParser):
        inside = False

        def handle_starttag(self, tag, attrs):
            self.inside = dict(attrs).get("id") == "result"

        def handle_endtag(self, tag):
            self.inside = False

        def handle_data(self, data):
            if self.inside:
                result.update(json.loads(data))

    _Result().feed(stdout)
    assert result, f"the harness produced no result; DOM was:\n{stdout[:2000]}"
    return result


@pytest.mark.browser
@pytest.mark.skipif(shutil.which("chromium") is None, reason="Debian's chromium is not installed")
def test_reference_report_in_browser(reference_report, tmp_path, dump_dom):
    result = _chromium_image_check(reference_report.outdir, tmp_path, dump_dom)
    expected = len(parse_page(reference_report.index).images)
    assert result["count"] == expected > 0
    assert result["broken"] == []


@pytest.mark.browser
@pytest.mark.skipif(shutil.which("chromium") is None, reason="Debian's chromium is not installed")
def test_browser_check_detects_broken_image(tiny, tmp_path, dump_dom):
    outdir = tmp_path / "report"
    render_report(outdir, names=["lag"], progress=False)
    (outdir / "lag" / "step_response.png").write_bytes(b"not an image")
    result = _chromium_image_check(outdir, tmp_path, dump_dom)
    assert result == {"count": 1, "broken": ["lag/step_response.png"]}


# --------------------------------------------------------------------------------------------
# nothing lost, nothing claimed falsely: staging, interrupts, unwritable or foreign OUTDIR


def _figure_run(stem: str):
    def run(t_final: float = 1.0) -> ScenarioResult:
        def plot(outdir: Path) -> list[Path]:
            import matplotlib.pyplot as plt

            fig, ax = plt.subplots(figsize=(2, 1), dpi=40)
            ax.plot([0.0, t_final], [0.0, 1.0])
            path = outdir / f"{stem}.png"
            fig.savefig(path)
            return [path]
        return ScenarioResult({"scenario": "quick", "stem": stem}, stem, plot)
    return run


def _snapshot(outdir: Path) -> dict[str, bytes]:
    return {p.relative_to(outdir).as_posix(): p.read_bytes()
            for p in sorted(outdir.rglob("*")) if p.is_file()}


def _no_staging_left(parent: Path) -> None:
    left = [p.name for p in parent.iterdir() if ".partial-" in p.name or ".previous-" in p.name]
    assert not left, left


_INTERRUPT_SCRIPT = textwrap.dedent("""
    import faulthandler, pathlib, signal, sys, time
    faulthandler.register(signal.SIGUSR1, all_threads=True)   # the test's report on a hang
    import adaptctl.scenarios as registry
    from adaptctl.scenarios import Scenario, ScenarioResult
    from adaptctl.cli import main

    marker = pathlib.Path(sys.argv[2])

    def quick(t_final=1.0):
        def plot(outdir):
            import matplotlib.pyplot as plt
            fig, ax = plt.subplots(figsize=(2, 1), dpi=40)
            fig.savefig(outdir / "new.png")
            return [outdir / "new.png"]
        return ScenarioResult({"scenario": "quick"}, "new", plot)

    def slow(t_final=1.0):
        # the interrupt a user's shell delivers: SIGINT unblocked and raising
        # KeyboardInterrupt, whatever this process inherited or a library installed; what it
        # found is printed for the failure message
        found = (signal.getsignal(signal.SIGINT), signal.pthread_sigmask(signal.SIG_BLOCK, []))
        print(f"SIGINT handler and blocked signals found: {found}", file=sys.stderr, flush=True)
        signal.signal(signal.SIGINT, signal.default_int_handler)
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
        marker.write_text("started")
        # short sleeps: a SIGINT handled just before a long sleep's system call would not
        # end that sleep; the loop's next iteration raises the KeyboardInterrupt
        for _ in range(6000):
            time.sleep(0.1)

    registry.scenarios = lambda: {
        "quick": Scenario("quick", "writes new.png", quick, order=1),
        "slow": Scenario("slow", "never ends", slow, order=2)}
    sys.exit(main(["report", sys.argv[1]]))
""")


def test_interrupt_leaves_the_previous_report(tmp_path):
    outdir = tmp_path / "report"
    previous = render_report(outdir, progress=False, scenarios={
        "quick": Scenario("quick", "writes old.png", _figure_run("old"))})
    assert previous.ok
    before = _snapshot(outdir)
    assert set(before) == {"index.html", "metrics.json", "quick/old.png"}
    marker = tmp_path / "started"
    proc = subprocess.Popen([sys.executable, "-c", _INTERRUPT_SCRIPT, str(outdir), str(marker)],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while not marker.exists():
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "the slow scenario never started"
            time.sleep(0.05)
        # the quick scenario of the new run has written new.png (in the staging directory)
        proc.send_signal(signal.SIGINT)
        try:
            out, err = proc.communicate(timeout=60)
        except subprocess.TimeoutExpired as exc:
            proc.send_signal(signal.SIGUSR1)        # where it hangs: every thread's stack
            time.sleep(1.0)
            proc.kill()
            out, err = proc.communicate()
            raise AssertionError(f"no exit 60 s after SIGINT; its threads:\n{err}") from exc
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130, err
    err = err.split("\n", 1)[1]                    # after the line of what slow() found
    assert err == "adaptctl report: interrupted\n" and "Traceback" not in err
    assert _snapshot(outdir) == before              # the previous report, byte for byte
    _no_staging_left(tmp_path)


def test_a_new_report_replaces_the_previous_one_whole(tmp_path):
    outdir = tmp_path / "report"
    render_report(outdir, progress=False, scenarios={
        "quick": Scenario("quick", "writes old.png", _figure_run("old")),
        "other": Scenario("other", "writes other.png", _figure_run("other"))})
    report = render_report(outdir, progress=False, scenarios={
        "quick": Scenario("quick", "writes new.png", _figure_run("new")),
        "broken": Scenario("broken", "raises", _broken_run)})
    assert report.outdir == outdir.resolve() and report.index == outdir.resolve() / "index.html"
    present = sorted(p.relative_to(outdir).as_posix() for p in outdir.rglob("*.png"))
    page = check_self_contained(outdir)
    assert present == sorted(page.images) == ["quick/new.png"]   # exactly the files present
    text = " ".join(page.text)
    assert "1 of 2 scenarios failed: broken" in text
    data = json.loads((outdir / "metrics.json").read_text())
    assert list(data["scenarios"]) == ["quick", "broken"]
    assert data["scenarios"]["broken"]["status"] == "failed"
    _no_staging_left(tmp_path)


def test_unwritable_outdir_fails_before_any_scenario_runs(tmp_path, capsys):
    ran = []

    def run(t_final: float = 1.0) -> ScenarioResult:
        ran.append(t_final)
        return ScenarioResult({"scenario": "x"}, "")

    blocker = tmp_path / "file"
    blocker.write_text("a file, not a directory")
    with pytest.raises(ReportError, match="is not writable"):
        render_report(blocker / "report", progress=False,
                      scenarios={"x": Scenario("x", "", run)})
    assert ran == []
    if os.geteuid() != 0:                          # root writes into read-only directories
        locked = tmp_path / "locked"
        locked.mkdir()
        locked.chmod(0o555)
        try:
            with pytest.raises(ReportError, match="is not writable"):
                render_report(locked / "report", progress=False,
                              scenarios={"x": Scenario("x", "", run)})
        finally:
            locked.chmod(0o755)
        assert ran == []


def test_cli_unwritable_outdir_is_one_line_exit_2(tiny, tmp_path, capsys):
    (tmp_path / "file").write_text("")
    assert main(["report", str(tmp_path / "file" / "report")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("adaptctl report: error: cannot write the report")
    assert err.count("\n") == 1


def test_outdir_holding_other_files_is_refused(tmp_path):
    outdir = tmp_path / "mine"
    outdir.mkdir()
    (outdir / "notes.txt").write_text("keep me")
    (outdir / "lag").mkdir()
    (outdir / "lag" / "data.csv").write_text("1,2")
    with pytest.raises(ReportError, match=r"not part of a report \(lag/data.csv, notes.txt\)"):
        render_report(outdir, progress=False, scenarios={"lag": TINY["lag"]})
    assert (outdir / "notes.txt").read_text() == "keep me"
    _no_staging_left(tmp_path)
    not_a_dir = tmp_path / "plain"
    not_a_dir.write_text("")
    with pytest.raises(ReportError, match="exists and is not a directory"):
        render_report(not_a_dir, progress=False, scenarios={"lag": TINY["lag"]})


@pytest.mark.fuzz("report-text")
@pytest.mark.parametrize("name", ["../x", "..", ".hidden", "a/b", "/abs", "", "x" * 101,
                                  "<script>"])
def test_scenario_names_that_leave_the_directory_are_refused(tmp_path, name):
    # the defect: a scenario named '../x' deleted the PNG files of tmp/x
    outside = tmp_path / "x"
    outside.mkdir()
    (outside / "keep.png").write_bytes(b"not mine to delete")
    scenario = Scenario(name, "", _figure_run("new"))
    with pytest.raises(ReportError, match="not usable as a folder name"):
        render_report(tmp_path / "out", progress=False, scenarios={name: scenario})
    with pytest.raises(ReportError, match="not usable as a folder name"):
        run_scenario(scenario, tmp_path / "out", {})
    assert (outside / "keep.png").read_bytes() == b"not mine to delete"
    assert not (tmp_path / "out").exists()


_PAYLOAD = "<script>alert('x')</script>"


@pytest.mark.fuzz("report-text")
def test_user_strings_are_escaped_in_the_page(tmp_path):
    def run(plant: str = "aircraft.json", t_final: float = 1.0) -> ScenarioResult:
        warnings.warn(f"odd plant {plant}", UserWarning, stacklevel=1)

        def plot(outdir: Path) -> list[Path]:
            import matplotlib.pyplot as plt

            fig, ax = plt.subplots(figsize=(2, 1), dpi=40)
            path = outdir / f"{_PAYLOAD.replace('/', '_')}.png"
            fig.savefig(path)
            return [path]
        metrics = {"scenario": "hostile", "plant": plant, _PAYLOAD: 1.0,
                   "signals": {f"y{_PAYLOAD}": {"rms": 0.5}, "u": {"rms": 0.1}},
                   "labels": [_PAYLOAD, "u"], "matrix": [[_PAYLOAD, "b"], ["c", "d"]]}
        return ScenarioResult(metrics, f"summary {_PAYLOAD}", plot)

    def fails(t_final: float = 1.0) -> ScenarioResult:
        raise ValueError(f"plant file {_PAYLOAD}.json is not readable")

    scenarios = {
        "hostile": Scenario("hostile", f"summary {_PAYLOAD}", run, papers=f"eq. {_PAYLOAD}"),
        "fails": Scenario("fails", "fails", fails),
    }
    report = render_report(tmp_path / "out", progress=False, scenarios=scenarios,
                           options={"hostile": {"plant": f"{_PAYLOAD}.json"}})
    page = check_self_contained(tmp_path / "out")
    assert "script" not in page.tags               # no element was injected
    html_text = (tmp_path / "out" / "index.html").read_text()
    assert "<script" not in html_text.lower()
    text = " ".join(page.text)
    # every payload arrives as text: options, metric keys and values, labels, error,
    # warning, summary, papers, figure caption
    assert text.count(_PAYLOAD) >= 9, text.count(_PAYLOAD)
    assert f"plant file {_PAYLOAD}.json is not readable" in text
    assert f"odd plant {_PAYLOAD}.json" in text
    assert f"plant = {_PAYLOAD}.json" in text
    assert [r.status for r in report.records] == ["ok", "failed"]
