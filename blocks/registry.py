"""The registry of actuator nonlinearities: every family's description, by name.

Each family module defines its :class:`~adaptctl.blocks.family.NonlinearityFamily` as
``FAMILY``; this module collects them.  The designs (:func:`adaptctl.mrac.design_mrac`,
:func:`adaptctl.mrac.design_state_tracking`), the ``design`` command and the scenarios look a
family up here instead of branching on its name, so a new family is one module (its laws, its
factories and its ``FAMILY``), one entry below and its tests.

Examples
--------
>>> list(FAMILIES)
['deadzone', 'backlash', 'hysteresis']
>>> family("deadzone").theta_names
('m_r', 'm_r b_r', 'm_l', 'm_l b_l')
>>> family("friction")
Traceback (most recent call last):
...
adaptctl.analysis.errors.InvalidValueError: unknown nonlinearity 'friction'; known: ['deadzone',
'backlash', 'hysteresis']
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType

from adaptctl.analysis.errors import InvalidValueError
from adaptctl.blocks.backlash import FAMILY as BACKLASH
from adaptctl.blocks.deadzone import FAMILY as DEADZONE
from adaptctl.blocks.family import NonlinearityFamily
from adaptctl.blocks.hysteresis import FAMILY as HYSTERESIS

__all__ = ["FAMILIES", "family"]

#: Every family by name, in the order the CLI and the scenarios list them.
FAMILIES: Mapping[str, NonlinearityFamily] = MappingProxyType(
    {f.name: f for f in (DEADZONE, BACKLASH, HYSTERESIS)})


def family(name: str | NonlinearityFamily) -> NonlinearityFamily:
    """The family registered as ``name`` (a family is returned as it is).

    Raises
    ------
    adaptctl.analysis.errors.InvalidValueError
        An unknown name; the message names it and the known ones.
    """
    if isinstance(name, NonlinearityFamily):
        return name
    try:
        return FAMILIES[name]
    except (KeyError, TypeError):
        raise InvalidValueError(f"unknown nonlinearity {name!r}; known: {list(FAMILIES)}") \
            from None
