"""The API reference pages, generated from each documented namespace's ``__all__``.

:func:`write_api_pages` writes one page per namespace of :data:`NAMESPACES` with an autosummary
table per kind of object, so a name added to a package's ``__all__`` is documented without an
edit of the docs.  An object re-exported by a less specific namespace
(``adaptctl.analysis.simulate``,
defined in ``adaptctl.analysis.simulation``) is documented once, in the most specific namespace that
exports it; :func:`resolve_alias` makes references to the re-exported name resolve there.
"""

from __future__ import annotations

import importlib
import inspect
from pathlib import Path

#: The documented namespaces, one page each; an object re-exported by a less specific one
#: (``adaptctl.analysis.simulate`` from ``adaptctl.analysis.simulation``) is documented once, where
# it is defined.
NAMESPACES = {
    "adaptctl.blocks": "Blocks: actuator nonlinearities, inverses, estimators, sources",
    "adaptctl.plants": "Plants: the 747 lateral dynamics and the five-bar robot",
    "adaptctl.mrac": "MRAC: decompositions, matching, adaptive designs, closed loops",
    "adaptctl.mrac.disturbance_decoupling": "Adaptive almost disturbance decoupling",
    "adaptctl.analysis": "Analysis: interactors, certificates, gains, frequency",
    "adaptctl.analysis.simulation": "Simulation engine and Monte Carlo",
    "adaptctl.analysis.dae": "DAE structure algorithms",
    "adaptctl.analysis.errors": "Errors",
    "adaptctl.analysis.signals": "Signal names and sampling times",
}
_KINDS = [("Classes", "class"), ("Exceptions", "exception"), ("Functions", "function"),
          ("Constants", "data")]


def _kind(obj) -> str:
    if inspect.isclass(obj):
        return "exception" if issubclass(obj, BaseException) else "class"
    if callable(obj):
        return "function"
    return "data"


def _home(namespace: str, name: str, obj) -> str:
    """The most specific documented namespace under ``namespace`` exporting this object."""
    best = namespace
    for other in NAMESPACES:
        if other.startswith(namespace + ".") and len(other) > len(best):
            module = importlib.import_module(other)
            if name in getattr(module, "__all__", ()) and getattr(module, name, None) is obj:
                best = other
    return best


def api_page(namespace: str) -> str:
    """reStructuredText of one namespace's page: its docstring and an autosummary per kind."""
    module = importlib.import_module(namespace)
    title = f"``{namespace}`` — {NAMESPACES[namespace]}"
    lines = [title, "=" * len(title), "", f".. automodule:: {namespace}", "   :no-members:", "",
             f".. currentmodule:: {namespace}", ""]
    groups: dict[str, list[str]] = {kind: [] for _, kind in _KINDS}
    submodules, elsewhere = [], {}
    for name in module.__all__:
        obj = getattr(module, name)
        if inspect.ismodule(obj):
            submodules.append(obj.__name__)
            continue
        home = _home(namespace, name, obj)
        if home != namespace:
            elsewhere.setdefault(home, []).append(name)
        else:
            groups[_kind(obj)].append(name)
    for heading, kind in _KINDS:
        if groups[kind]:
            lines += [heading, "-" * len(heading), "", ".. autosummary::",
                      "   :toctree: generated/", ""]
            lines += [f"   {name}" for name in sorted(groups[kind], key=str.lower)]
            lines.append("")
    if submodules or elsewhere:
        lines += ["Subpackages and re-exports", "-" * 26, ""]
        for sub in submodules:
            if sub in NAMESPACES:
                lines.append(f"* :mod:`{sub}` — {NAMESPACES[sub]}")
        for home, names in elsewhere.items():
            refs = ", ".join(f":obj:`~{home}.{n}`" for n in sorted(names, key=str.lower))
            lines.append(f"* from :mod:`{home}`, importable as ``{namespace}.NAME``: {refs}")
        lines.append("")
    return "\n".join(lines)


def aliases() -> dict[str, str]:
    """``{re-exported name: documented name}``, e.g. ``adaptctl.analysis.simulate`` to its home."""
    found = {}
    for namespace in NAMESPACES:
        module = importlib.import_module(namespace)
        for name in module.__all__:
            obj = getattr(module, name)
            if not inspect.ismodule(obj):
                home = _home(namespace, name, obj)
                if home != namespace:
                    found[f"{namespace}.{name}"] = f"{home}.{name}"
    return found



def resolve_alias(app, env, node, contnode):
    """``missing-reference`` hook: resolve ``adaptctl.analysis.simulate`` where it is documented."""
    if node.get("refdomain") != "py":
        return None
    target = node["reftarget"]
    candidates = [target]
    if node.get("py:module"):
        candidates.insert(0, f"{node['py:module']}.{target}")
    for name in candidates:
        head, _, attr = name.rpartition(".")
        home = _ALIASES.get(name) or (_ALIASES.get(head) and f"{_ALIASES[head]}.{attr}")
        if home:
            return env.get_domain("py").resolve_xref(env, node["refdoc"], app.builder,
                                                    node["reftype"], home, node, contnode)
    return None


_ALIASES: dict[str, str] = {}


def setup(app):
    """Sphinx extension entry point: resolve references to re-exported names."""
    _ALIASES.update(aliases())
    app.connect("missing-reference", resolve_alias)
    return {"parallel_read_safe": True, "parallel_write_safe": True}


def write_api_pages(outdir: Path) -> None:
    """Write ``<namespace>.rst`` into ``outdir`` for every documented namespace (if changed)."""
    outdir.mkdir(exist_ok=True)
    for namespace in NAMESPACES:
        path = outdir / f"{namespace}.rst"
        text = api_page(namespace)
        if not path.exists() or path.read_text() != text:
            path.write_text(text)

