"""Plants named on the command line: the built-in ``aircraft`` or a JSON file.

A plant file holds ``{"A": [[...]], "B": [[...]], "C": [[...]], "D": [[...]] (optional),
"dt": 0 or a sampling period (optional)}``.
"""

from __future__ import annotations

import json
from pathlib import Path

import control
import numpy as np

from analysis.errors import PlantFileError
from plants import aircraft_lateral


def load_plant(spec: str, dt: float | None = None) -> control.StateSpace:
    """Plant from ``"aircraft"`` (747 lateral, ``y = [phi, psi]``) or a JSON file path.

    Parameters
    ----------
    spec : str
        ``"aircraft"`` or the path of a JSON plant file.
    dt : float, optional
        For ``aircraft``: sampling period of the zero-order-hold discretisation.

    Raises
    ------
    PlantFileError
        Unreadable file, invalid JSON, missing or inconsistent matrices.

    Examples
    --------
    >>> load_plant("aircraft").output_labels
    ['phi', 'psi']
    >>> import json, tempfile, os
    >>> with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
    ...     json.dump({"A": [[-1.0]], "B": [[2.0]], "C": [[1.0]], "dt": 0.1}, f)
    >>> load_plant(f.name).dt
    0.1
    >>> os.unlink(f.name)
    """
    if spec == "aircraft":
        return aircraft_lateral(dt=dt)
    path = Path(spec)
    try:
        data = json.loads(path.read_text())
    except OSError as exc:
        raise PlantFileError(f"cannot read plant file {spec!r}: {exc.strerror}") from None
    except json.JSONDecodeError as exc:
        raise PlantFileError(f"plant file {spec!r} is not valid JSON: {exc.msg}") from None
    if not isinstance(data, dict):
        raise PlantFileError(f"plant file {spec!r} must hold a JSON object with A, B, C")
    missing = [k for k in ("A", "B", "C") if k not in data]
    if missing:
        raise PlantFileError(f"plant file {spec!r} lacks {', '.join(missing)}")
    try:
        A, B, C = (np.atleast_2d(np.asarray(data[k], dtype=float)) for k in ("A", "B", "C"))
        D = np.asarray(data.get("D", np.zeros((C.shape[0], B.shape[1]))), dtype=float)
        file_dt = data.get("dt", 0) or 0
        return control.ss(A, B, C, D, dt=file_dt if dt is None else dt, name=path.stem)
    except (ValueError, TypeError) as exc:
        raise PlantFileError(f"plant file {spec!r} does not describe a plant: {exc}") from None
