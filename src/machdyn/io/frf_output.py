"""An FRF's files as one set: CSV, JSON, a magnitude/phase PNG and a UFF 58 file."""

from __future__ import annotations

import csv
import io
import json
import tempfile
from pathlib import Path


def frf_csv(result) -> str:
    """One row per frequency line: ``frequency_hz`` and, per pair, real, imaginary and
    magnitude (m/N) and phase (deg)."""
    cols = result.columns()
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(list(cols))
    for row in zip(*cols.values()):
        w.writerow([f"{v:.9g}" for v in row])
    return buf.getvalue()


def frf_files(result, points) -> dict[str, bytes]:
    """``{"frf.csv", "frf.json", "frf.png", "frf.uff"}``; ``points`` are the model's point
    names, in order (the UFF node numbers 1, 2, ...)."""
    from ..report._figures import png_bytes
    from ..report.frf_plots import frf_figure
    from .uff import write_uff

    with tempfile.TemporaryDirectory() as tmp:
        path = write_uff(Path(tmp) / "frf.uff", result, points=list(points))
        uff = Path(path).read_bytes()
    return {"frf.csv": frf_csv(result).encode(),
            "frf.json": json.dumps(result.to_json(), indent=1).encode(),
            "frf.png": png_bytes(frf_figure(result)),
            "frf.uff": uff}
