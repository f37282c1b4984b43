"""Reusable block-diagram elements, all python-control systems.

Actuator nonlinearities and their (adaptive) inverses, estimators and signal sources.
"""

__all__: list[str] = []
