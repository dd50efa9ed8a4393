"""What every benchmark writes: the machine it ran on beside its figures, and its charts."""

from __future__ import annotations

import os
import platform
from pathlib import Path


def machine() -> dict:
    """The processor and the number of cores of this machine, for a result's JSON."""
    return {"machine": platform.processor() or platform.machine(), "cpus": os.cpu_count()}


def save_figure(fig, path: Path | str) -> None:
    """Write a matplotlib figure as a 120 dpi PNG, laid out tight, and free it."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
