"""The documentation site: its sources cover the public API, and the built site renders offline.

The source checks run in the default suite.  The checks of the built site need ``make docs``
first (they skip otherwise); ``.ci/run`` runs them right after building.  The browser check
loads the site in headless Chromium where it is installed, like the report's browser test.
"""

from __future__ import annotations

import importlib
import importlib.util
import json
import re
import shutil
import textwrap
import tomllib
from html.parser import HTMLParser
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"
SITE = DOCS / "_build" / "html"

#: The MRAC design entry point whose API page the browser check opens.
DESIGN_ENTRY_POINT = "adaptctl.mrac.design_mrac"
#: The gallery example whose figure the browser check loads.
GALLERY_EXAMPLE = "aircraft_mrac"


def _api_pages():
    spec = importlib.util.spec_from_file_location("api_pages", DOCS / "_ext" / "api_pages.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


# --------------------------------------------------------------------------------------------
# sources


def test_every_public_name_has_an_api_entry():
    """Each name of each documented ``__all__`` is in its page's autosummary or re-exports."""
    api = _api_pages()
    for namespace in ("adaptctl.blocks", "adaptctl.plants", "adaptctl.mrac", "adaptctl.analysis",
                      "adaptctl.analysis.dae",
                      "adaptctl.analysis.simulation"):
        assert namespace in api.NAMESPACES
    for namespace in api.NAMESPACES:
        module = importlib.import_module(namespace)
        page = api.api_page(namespace)
        autosummary = set(re.findall(r"^   (\w+)$", page, re.M))
        reexported = set(re.findall(r":obj:`~[\w.]+\.(\w+)`", page))
        submodules = set(re.findall(r":mod:`([\w.]+)`", page))
        for name in module.__all__:
            obj = getattr(module, name)
            if hasattr(obj, "__path__") or type(obj).__name__ == "module":
                full = obj.__name__
                assert full not in api.NAMESPACES or full in submodules, (namespace, name)
            else:
                assert (name in autosummary) != (name in reexported), (namespace, name)


def test_reexported_names_are_documented_once_where_defined():
    api = _api_pages()
    aliases = api.aliases()
    assert aliases["adaptctl.analysis.simulate"] == "adaptctl.analysis.simulation.simulate"
    assert aliases["adaptctl.mrac.robot_add_controller"] == \
        "adaptctl.mrac.disturbance_decoupling.robot_add_controller"
    assert "simulate" not in re.findall(r"^   (\w+)$", api.api_page("adaptctl.analysis"), re.M)
    page = api.api_page("adaptctl.analysis.simulation")
    assert "simulate" in re.findall(r"^   (\w+)$", page, re.M)


def test_cli_reference_comes_from_the_parser():
    text = (DOCS / "cli.rst").read_text()
    assert ".. argparse::" in text
    assert ":module: adaptctl.cli" in text and ":func: build_parser" in text


def test_guide_pages_are_doctested():
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["pytest"]["ini_options"]
    assert "docs/guide" in config["testpaths"]
    assert "--doctest-glob=*.rst" in config["addopts"]
    pages = sorted((DOCS / "guide").glob("*.rst"))
    index = (DOCS / "index.rst").read_text()
    assert len(pages) >= 7
    for page in pages:
        assert f"guide/{page.stem}" in index, page.name
        if page.stem != "paper_map":
            assert ">>> " in page.read_text(), f"{page.name} has no runnable example"


def _resolve(dotted: str):
    """The object named by ``package.module.name.attr``: longest importable module, then attrs."""
    parts = dotted.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:cut]))
        except ModuleNotFoundError:
            continue
        for attr in parts[cut:]:
            obj = getattr(obj, attr)
        return obj
    raise AssertionError(f"{dotted}: no importable module")


def test_paper_map_names_real_functions():
    """Every ``:obj:`` of the equation map is an importable public object."""
    text = (DOCS / "guide" / "paper_map.rst").read_text()
    targets = re.findall(r":obj:`([\w.]+)`", text)
    assert len(targets) > 30
    for target in targets:
        assert _resolve(target) is not None, target
    readme = (ROOT / "README.md").read_text()
    assert "docs/guide/paper_map.rst" in readme
    assert "| | Algorithm 1: generalized characteristic number |" not in readme


def test_every_example_has_a_gallery_title():
    for script in sorted((ROOT / "examples").glob("*.py")):
        lines = script.read_text().splitlines()
        title = lines[0].removeprefix('"""')
        assert title and set(lines[1]) == {"="} and len(lines[1]) >= len(title), script.name
    assert (ROOT / "examples" / "GALLERY_HEADER.rst").exists()


# --------------------------------------------------------------------------------------------
# the built site

built = pytest.mark.skipif(not (SITE / "index.html").exists(),
                           reason="the site is not built: run `make docs` first")


class _Page(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.urls: list[tuple[str, str]] = []

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag == "script" and attrs.get("src"):
            self.urls.append((tag, attrs["src"]))
        if tag == "link" and attrs.get("href"):
            self.urls.append((tag, attrs["href"]))
        if tag in ("img", "iframe", "source") and attrs.get("src"):
            self.urls.append((tag, attrs["src"]))


@built
def test_built_site_loads_nothing_from_the_network():
    """No page loads a script, style sheet, font or image from another host."""
    pages = sorted(SITE.rglob("*.html"))
    assert len(pages) > 50
    for page in pages:
        parser = _Page()
        parser.feed(page.read_text(encoding="utf-8"))
        for tag, url in parser.urls:
            assert not re.match(r"(https?:)?//", url), f"{page.relative_to(SITE)}: <{tag}> {url}"
    for sheet in SITE.rglob("*.css"):
        assert not re.search(r"url\(\s*['\"]?(https?:)?//", sheet.read_text(errors="replace")), \
            sheet
    assert (SITE / "_static" / "mathjax" / "tex-chtml.js").exists()


@built
def test_built_site_has_every_page():
    api = _api_pages()
    for namespace in api.NAMESPACES:
        assert (SITE / "api" / f"{namespace}.html").exists(), namespace
    assert (SITE / "api" / "generated" / f"{DESIGN_ENTRY_POINT}.html").exists()
    assert (SITE / "cli.html").exists()
    cli = (SITE / "cli.html").read_text(encoding="utf-8")
    for command in ("interactor", "analyze", "run", "report"):
        assert f"adaptctl {command}" in cli, command
    for script in (ROOT / "examples").glob("*.py"):
        assert (SITE / "gallery" / f"{script.stem}.html").exists(), script.name


def _chromium_site_check(tmp_path: Path, dump_dom) -> dict:
    """Walk the built site from index.html in headless Chromium, as a reader clicks through.

    A harness page next to index.html loads pages into an iframe, following links from the
    index: reference -> the design entry point's package page -> its API page; gallery index ->
    the example; and a guide page with formulas, waiting for MathJax.  It writes what it found
    into its own DOM, which ``--dump-dom`` prints.
    """
    package = DESIGN_ENTRY_POINT.rpartition(".")[0]
    harness = SITE / "_site_check.html"
    harness.write_text(textwrap.dedent("""\
        <!DOCTYPE html><html><body>
        <iframe id="f" style="width:1200px;height:900px"></iframe>
        <script>
        const f = document.getElementById("f");
        const out = {};
        function load(url) {
          return new Promise(function (resolve) {
            f.onload = function () { resolve(f.contentDocument); };
            f.src = url;
          });
        }
        function link(doc, suffix) {
          const a = Array.from(doc.querySelectorAll("a[href]")).find(function (a) {
            return new URL(a.href).pathname.endsWith(suffix);
          });
          if (!a) { throw new Error("no link to " + suffix + " in " + doc.location.pathname); }
          return a.href;
        }
        function report() {
          const pre = document.createElement("pre");
          pre.id = "result";
          pre.textContent = JSON.stringify(out);
          document.body.appendChild(pre);
        }
        (async function () {
          const index = await load("index.html");
          out.index_title = index.title;
          let doc = await load(link(index, "/reference.html"));
          doc = await load(link(doc, "/api/PACKAGE.html"));
          doc = await load(link(doc, "/api/generated/NAME.html"));
          const dt = doc.getElementById("NAME");
          out.api = {
            signature: dt ? dt.textContent : null,
            fields: Array.from(doc.querySelectorAll("dl.field-list > dt, p.rubric"))
                         .map(function (e) { return e.textContent.trim().replace(/:$/, ""); }),
            doctests: doc.querySelectorAll(".highlight-pycon, .doctest").length,
          };
          doc = await load(link(index, "/gallery/index.html"));
          doc = await load(link(doc, "/gallery/EXAMPLE.html"));
          out.gallery = Array.from(doc.querySelectorAll("img.sphx-glr-single-img, " +
                                                        "img.sphx-glr-multi-img"))
            .map(function (i) {
              return {src: i.getAttribute("src"), complete: i.complete,
                      width: i.naturalWidth, height: i.naturalHeight};
            });
          doc = await load(link(index, "/guide/mrac_design.html"));
          const mj = f.contentWindow.MathJax;
          if (mj && mj.startup) { await mj.startup.promise; }
          out.math = {mathjax: !!mj, rendered: doc.querySelectorAll("mjx-container").length,
                      errors: doc.querySelectorAll("mjx-merror").length};
        })().catch(function (e) { out.error = String(e); }).finally(report);
        </script></body></html>
        """).replace("PACKAGE", package).replace("NAME", DESIGN_ENTRY_POINT)
        .replace("EXAMPLE", GALLERY_EXAMPLE))
    stdout = dump_dom(harness, tmp_path / "profile", 30000)
    match = re.search(r'<pre id="result">(.*?)</pre>', stdout, re.S)
    assert match, f"the harness produced no result; DOM was:\n{stdout[:2000]}"
    text = match.group(1).replace("&quot;", '"').replace("&lt;", "<").replace("&gt;", ">")
    return json.loads(text.replace("&amp;", "&"))


@built
@pytest.mark.browser
@pytest.mark.skipif(shutil.which("chromium") is None, reason="Debian's chromium is not installed")
def test_site_in_browser(tmp_path, dump_dom):
    result = _chromium_site_check(tmp_path, dump_dom)
    assert "error" not in result, result
    assert "adaptctl" in result["index_title"]
    api = result["api"]
    assert api["signature"] and DESIGN_ENTRY_POINT.rpartition(".")[2] in api["signature"]
    assert "Parameters" in api["fields"] and "Returns" in api["fields"], api["fields"]
    assert api["doctests"] >= 1
    figures = result["gallery"]
    assert figures, "the gallery example shows no figure"
    for figure in figures:
        assert figure["complete"] and figure["width"] >= 200 and figure["height"] >= 100, figure
    assert result["math"]["mathjax"] and result["math"]["rendered"] >= 1, result["math"]
    assert result["math"]["errors"] == 0
