"""Signals and figures shared by the aircraft scenarios."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import control
import numpy as np

__all__ = ["signal_rows", "channel_panels"]


def signal_rows(resp: control.TimeResponseData, name: str) -> np.ndarray:
    """The rows ``name[0], name[1], ...`` of a response's outputs."""
    labels = resp.output_labels
    return resp.outputs[[i for i, lab in enumerate(labels) if lab.startswith(name + "[")]]


def channel_panels(responses: Mapping[str, control.TimeResponseData], signal: str,
                   title: str, ylabels: Sequence[str], path: Path) -> Path:
    """One panel per channel of ``signal``, every design's trace in it; saved as ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(ylabels), 1, figsize=(7, 5), sharex=True)
    for i, ax in enumerate(np.atleast_1d(axes)):
        for design, res in responses.items():
            ax.plot(res.time, signal_rows(res, signal)[i], label=design)
        ax.set_ylabel(ylabels[i])
        ax.grid(True)
    axes[0].legend(fontsize=7)
    axes[0].set_title(title)
    axes[-1].set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
