"""Plants named on the command line: the built-in ``aircraft`` or a JSON file.

A plant file holds ``{"A": [[...]], "B": [[...]], "C": [[...]], "D": [[...]] (optional),
"dt": 0 or a sampling period (optional)}``, UTF-8 encoded.

Everything in the file is checked before it is used: a file above :data:`MAX_FILE_BYTES`, or
matrices above :data:`adaptctl.analysis.validation.MAX_STATES` states (or a command's own smaller
limit) are refused before the file is read or any array is allocated; ``NaN``, ``Infinity``,
``null``, strings, booleans, ragged or empty matrices and a non-finite or negative ``dt`` are
refused with
:class:`~adaptctl.analysis.errors.PlantFileError` naming the file, the entry and the value.

``dt`` (the ``--dt`` option) means the same for every plant source: *the sampling period of a
zero-order-hold discretisation of a continuous plant*.  The continuous ``aircraft`` and a
continuous plant file (``"dt": 0``) are discretised with ``control.sample_system`` (ZOH); a plant
file that is already discrete is accepted only when ``dt`` equals its own period (resampling a
discrete plant is refused rather than guessed).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import control
import numpy as np

from adaptctl.analysis.errors import AdaptctlError, PlantFileError
from adaptctl.analysis.validation import (
    MAX_CHANNELS,
    MAX_STATES,
    check_size,
    checked_array,
    checked_dt,
)
from adaptctl.plants import aircraft_lateral

__all__ = ["MAX_FILE_BYTES", "load_plant"]

#: Largest plant file read (bytes): a dense 1000-state plant in JSON is about 20 MB.
MAX_FILE_BYTES = 64 * 2**20


def _dims(value, key: str, spec: str) -> tuple[int, int]:
    """Rows and columns of a nested-list matrix, read without converting it."""
    if isinstance(value, int | float) and not isinstance(value, bool):
        return 1, 1
    if not isinstance(value, list):
        raise PlantFileError(
            f"plant file {spec!r}: {key} must be a list of rows of numbers, got "
            f"{type(value).__name__} {json.dumps(value)[:60]}")
    if not value:
        raise PlantFileError(f"plant file {spec!r}: {key} is empty")
    if all(isinstance(r, list) for r in value):
        return len(value), max(len(r) for r in value)
    return 1, len(value)


def _check_dims(data: dict, spec: str, max_states: int) -> None:
    """Refuse matrices above the limits from their list lengths, before any conversion."""
    n_a, m_a = _dims(data["A"], "A", spec)
    n_b, m_b = _dims(data["B"], "B", spec)
    p_c, n_c = _dims(data["C"], "C", spec)
    try:
        check_size(max(n_a, m_a, n_b, n_c), max(m_b, p_c), f"plant file {spec!r}", max_states)
    except AdaptctlError as exc:
        raise PlantFileError(str(exc)) from None


def _has_bool(value) -> bool:
    if isinstance(value, list):
        return any(_has_bool(v) for v in value)
    return isinstance(value, bool)


def _matrix(value, key: str, spec: str) -> np.ndarray:
    if _has_bool(value):                        # numpy would read true/false as 1.0/0.0
        raise PlantFileError(f"plant file {spec!r}: {key} must hold numbers, got a true/false "
                             f"entry in {json.dumps(value)[:60]}")
    try:
        arr = checked_array(value, key)
    except AdaptctlError as exc:
        raise PlantFileError(f"plant file {spec!r}: {exc}") from None
    if arr.ndim > 2:
        raise PlantFileError(f"plant file {spec!r}: {key} must be a matrix, got shape {arr.shape}")
    return np.atleast_2d(arr)


def _file_dt(data: dict, spec: str) -> float:
    value = data.get("dt", 0)
    if value is None:
        value = 0
    if value is True:
        raise PlantFileError(f"plant file {spec!r}: dt must be a number (0 for continuous "
                             "time or the sampling period), got true")
    try:
        return checked_dt(value, "dt")
    except AdaptctlError as exc:
        raise PlantFileError(f"plant file {spec!r}: {exc}") from None


def _discretised(plant: control.StateSpace, dt: float | None, spec: str) -> control.StateSpace:
    if dt is None:
        return plant
    if plant.isdtime(strict=True):
        if math.isclose(float(plant.dt), dt, rel_tol=1e-12):
            return plant
        raise PlantFileError(
            f"plant file {spec!r} is already discrete with dt = {plant.dt:g}; --dt {dt:g} "
            "(the period of a zero-order-hold discretisation) applies to continuous plants "
            "only")
    return control.sample_system(plant, dt, method="zoh", name=plant.name)


def load_plant(spec: str, dt: float | None = None, *,
               max_states: int = MAX_STATES) -> control.StateSpace:
    """Plant from ``"aircraft"`` (747 lateral, ``y = [phi, psi]``) or a JSON file path.

    Parameters
    ----------
    spec : str
        ``"aircraft"`` or the path of a JSON plant file.
    dt : float, optional
        Sampling period of a zero-order-hold discretisation of the (continuous) plant, for
        every plant source; a discrete plant file only accepts its own period.
    max_states : int, optional
        Largest accepted number of states (default
        :data:`adaptctl.analysis.validation.MAX_STATES`); a command may pass a smaller limit.

    Raises
    ------
    PlantFileError
        Unreadable, non-UTF-8 or oversized file, invalid JSON, missing, non-numeric,
        non-finite, ragged or inconsistent matrices, a bad ``dt``, more states than
        ``max_states``, or ``--dt`` on a discrete plant file with another period.

    Examples
    --------
    >>> load_plant("aircraft").output_labels
    ['phi', 'psi']
    >>> import json, tempfile, os
    >>> with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
    ...     json.dump({"A": [[-1.0]], "B": [[2.0]], "C": [[1.0]], "dt": 0.1}, f)
    >>> load_plant(f.name).dt
    0.1
    >>> with open(f.name, "w") as g:
    ...     json.dump({"A": [[-1.0]], "B": [[2.0]], "C": [[1.0]]}, g)
    >>> load_plant(f.name, dt=0.5).dt     # zero-order hold of the continuous plant
    0.5
    >>> os.unlink(f.name)
    """
    if dt is not None:
        try:
            dt = checked_dt(dt, "--dt")
        except AdaptctlError as exc:
            raise PlantFileError(str(exc)) from None
        if not dt or dt is True:
            raise PlantFileError(f"--dt must be a finite sampling period > 0, got {dt!r}")
    if spec == "aircraft":
        return aircraft_lateral(dt=dt)
    path = Path(spec)
    try:
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise PlantFileError(f"plant file {spec!r} has {size} bytes, above the limit of "
                                 f"{MAX_FILE_BYTES} bytes")
        text = path.read_bytes().decode("utf-8")
    except OSError as exc:
        raise PlantFileError(f"cannot read plant file {spec!r}: {exc.strerror}") from None
    except UnicodeDecodeError as exc:
        raise PlantFileError(f"plant file {spec!r} is not UTF-8 text: byte "
                             f"{exc.object[exc.start]:#04x} at offset {exc.start}") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise PlantFileError(f"plant file {spec!r} is not valid JSON: {exc.msg} (line "
                             f"{exc.lineno}, column {exc.colno})") from None
    except RecursionError:
        raise PlantFileError(f"plant file {spec!r} is nested too deeply") from None
    if not isinstance(data, dict):
        raise PlantFileError(f"plant file {spec!r} must hold a JSON object with A, B, C, got "
                             f"{type(data).__name__}")
    missing = [k for k in ("A", "B", "C") if k not in data]
    if missing:
        raise PlantFileError(f"plant file {spec!r} lacks {', '.join(missing)}")
    unknown = sorted(set(data) - {"A", "B", "C", "D", "dt"})
    if unknown:
        raise PlantFileError(f"plant file {spec!r} has unknown keys {unknown} (allowed: A, B, "
                             "C, D, dt)")
    _check_dims(data, spec, max_states)
    A, B, C = (_matrix(data[k], k, spec) for k in ("A", "B", "C"))
    D = np.zeros((C.shape[0], B.shape[1]))
    if "D" in data:
        D_value = _matrix(data["D"], "D", spec)
        D = np.full(D.shape, D_value[0, 0]) if D_value.size == 1 else D_value
    file_dt = _file_dt(data, spec)
    n = A.shape[0]
    if A.shape != (n, n):
        raise PlantFileError(f"plant file {spec!r} does not describe a plant: A must be "
                             f"square, got shape {A.shape}")
    if B.shape[0] != n or C.shape[1] != n or D.shape != (C.shape[0], B.shape[1]):
        raise PlantFileError(
            f"plant file {spec!r} does not describe a plant: inconsistent shapes A {A.shape}, "
            f"B {B.shape}, C {C.shape}, "
            f"D {D.shape} (need A (n, n), B (n, m), C (p, n), D (p, m))")
    if B.shape[1] > MAX_CHANNELS or C.shape[0] > MAX_CHANNELS:
        raise PlantFileError(f"plant file {spec!r}: more than {MAX_CHANNELS} inputs/outputs")
    plant = control.ss(A, B, C, D, dt=file_dt, name=path.stem or "plant")
    return _discretised(plant, dt, spec)
