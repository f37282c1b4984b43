"""adaptctl application layer: the ``adaptctl`` command, the reference scenarios and the report.

The library proper lives in the top-level packages ``blocks``, ``plants``, ``mrac`` and
``analysis``; nothing there imports this package.
"""

__version__ = "0.1.0"
