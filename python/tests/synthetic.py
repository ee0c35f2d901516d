"""Synthetic run outputs for the analysis tests (no consph binary): a
snapshot-layout file with shuffled rows and a diagnostics.csv."""

from __future__ import annotations

import csv

import h5py
import numpy as np


def write_snapshot(path, time, pos, mass, ids=None, seed=0, **fields):
    """A snapshot-layout file; the rows are written in a shuffled order."""
    n = len(pos)
    ids = np.arange(1, n + 1, dtype=np.uint64) if ids is None else np.asarray(ids, np.uint64)
    order = np.random.default_rng(seed).permutation(n)
    path.parent.mkdir(parents=True, exist_ok=True)
    with h5py.File(path, "w") as f:
        f.create_group("Header").attrs["Time"] = float(time)
        g = f.create_group("PartType0")
        g["Coordinates"] = np.asarray(pos, dtype=float)[order]
        g["Masses"] = np.broadcast_to(np.asarray(mass, dtype=float), (n,))[order]
        g["ParticleIDs"] = ids[order]
        for name, value in fields.items():
            g[name] = np.asarray(value)[order]
    return path


def write_diagnostics(out, columns: dict):
    """diagnostics.csv from equal-length arrays (step added when absent)."""
    n = len(next(iter(columns.values())))
    columns = {"step": np.arange(n), **columns}
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "diagnostics.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(list(columns))
        for i in range(n):
            w.writerow([repr(float(columns[k][i])) for k in columns])
