"""Render time of one picture of the field: 10^3, 10^4 and 10^5 disks, PNG and SVG.

    python -m bench.render [--out bench/results]

A sheared-lattice frame of each size (rows x 100 or 1000 columns, random velocities),
coloured by relative speed, with the force chains of its neighbours in contact; the
median of three renders each.
"""

from __future__ import annotations

import argparse
import io
import json
import statistics
import time
from pathlib import Path

import numpy as np

from snoflo.service.render import Frame, draw

D = 1e-3
SIZES = ((1_000, 100), (10_000, 100), (100_000, 1_000))


def lattice_frame(n: int, width: int) -> Frame:
    """n disks in rows of `width`, touching their right neighbours with random forces."""
    rows = n // width
    ii, jj = np.meshgrid(np.arange(rows), np.arange(width), indexing="ij")
    pos = np.column_stack([(jj.ravel() + 0.5) * D, (ii.ravel() + 1.0) * D])
    rng = np.random.default_rng(0)
    walls = np.vstack([np.column_stack([(np.arange(width) + 0.5) * D, np.zeros(width)]),
                       np.column_stack([(np.arange(width) + 0.5) * D,
                                        np.full(width, (rows + 1) * D)])])  # fmt: skip
    i = np.arange(n)
    j = np.where(jj.ravel() + 1 < width, i + 1, i - width + 1)
    contacts = (i, j, rng.uniform(0.1, 1.0, n))
    return Frame(0, 1, 0.0, pos, rng.normal(size=pos.shape), walls, width * D,
                 (rows + 1) * D, D, contacts)  # fmt: skip


def measure(n: int, width: int, fmt: str) -> float:
    frame = lattice_frame(n, width)
    walls = []
    for _ in range(3):
        started = time.perf_counter()
        fig, _ = draw(frame, "speed", forces=True)
        fig.savefig(io.BytesIO(), format=fmt, dpi=110)
        walls.append(time.perf_counter() - started)
    return statistics.median(walls)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="bench/results")
    args = parser.parse_args(argv)
    rows = []
    for n, width in SIZES:
        for fmt in ("png", "svg"):
            seconds = measure(n, width, fmt)
            rows.append({"disks": n, "format": fmt, "seconds": seconds})
            print(f"{n:7d} disks  {fmt}  {seconds:.2f} s")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    doc = {"benchmark": "render", "colour": "speed", "forces": True, "results": rows}
    (out / "render.json").write_text(json.dumps(doc, indent=2))


if __name__ == "__main__":
    main()
