"""The plotting helpers shared by the analyses: :func:`pyplot` (matplotlib
with the non-interactive Agg backend) and :func:`save_figure`, the one way a
figure is written (atomically: to a hidden temporary file, then renamed, so
that an interrupted run never leaves a half-written PNG; then closed).
"""

from __future__ import annotations

import os
from pathlib import Path


def pyplot():
    """``matplotlib.pyplot`` on the Agg backend (no display needed)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def save_figure(fig, path, dpi: int = 120, tight: bool = False) -> Path:
    """Write *fig* to *path* as PNG at *dpi* (after ``tight_layout`` when
    *tight*), close it and return *path*."""
    import matplotlib.pyplot as plt
    path = Path(path)
    if tight:
        fig.tight_layout()
    tmp = path.with_name(f".{path.name}.tmp")
    fig.savefig(tmp, dpi=dpi, format="png")
    os.replace(tmp, path)
    plt.close(fig)
    return path
