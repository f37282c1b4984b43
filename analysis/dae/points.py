"""Operating points given as mappings or arrays over the differential variables, and samplers."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import sympy as sp

from adaptctl.analysis.dae.linalg import Sampler

__all__ = ["as_point", "sampler_for"]


def as_point(dae, point) -> dict | None:
    """Normalise ``point`` (mapping by symbol or name, or array over ``dae.x``) to a dict."""
    if point is None:
        return None
    if isinstance(point, Mapping):
        by_name = {str(s): s for s in dae.x}
        out = {}
        for k, v in point.items():
            key = k if isinstance(k, sp.Symbol) else by_name.get(str(k))
            if key not in set(dae.x):
                raise ValueError(f"point: {k!r} is not a differential variable of the DAE")
            out[key] = float(v)
        missing = [s for s in dae.x if s not in out]
        if missing:
            raise ValueError(f"point lacks values for {', '.join(map(str, missing))}")
        out = {s: out[s] for s in dae.x}
    else:
        arr = np.asarray(point, dtype=float).ravel()
        if arr.size != dae.n:
            raise ValueError(f"point has {arr.size} entries, the DAE has {dae.n} states")
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"point has non-finite entries: {arr}")
        out = dict(zip(dae.x, arr.tolist(), strict=True))
    for s, (low, high) in getattr(dae, "domain", {}).items():
        if s in out and not low <= out[s] <= high:
            raise ValueError(f"point: {s} = {out[s]} lies outside the domain [{low}, {high}]")
    return out


def sampler_for(dae, point: dict | None = None, symbols=None) -> Sampler:
    """Sample points for ``dae``'s rank decisions: near ``point``, inside ``dae.domain``."""
    return Sampler(dae.x if symbols is None else symbols, point=point,
                   domain=getattr(dae, "domain", None))
