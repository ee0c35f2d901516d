#!/usr/bin/env python3
"""Full-size validation of the density estimate on a uniform lattice.

Runs the density-only scene on a 64^3 cubic lattice (periodic unit box,
density 1) for several neighbour numbers and kernels, and prints the largest
relative density error max |rho - 1| and the mean neighbour count. The
Wendland kernels over-estimate the density by their self-contribution bias
(Dehnen & Aly 2012, section 2.4): the foundation issue asks for < 5e-3 at
n >= 100 and < 1e-3 at n >= 200 for Wendland C4. The test suite checks the
same bounds at 32^3 (tests/density.rs).

    .venv/bin/python scripts/validation/validate_density.py [--n-particles 262144]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import h5py
import numpy as np

from consph import tools as ct

BOUNDS = [(100, 5e-3), (200, 1e-3)]


def bound_for(n: float) -> float | None:
    ok = [b for n0, b in BOUNDS if n >= n0]
    return min(ok) if ok else None


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n-particles", type=int, default=64**3)
    ap.add_argument("--neighbours", default="100,150,200,300,500,1000")
    ap.add_argument("--kernels", default="wendland_c4,wendland_c2,wendland_c6")
    ap.add_argument("--threads", type=int, default=None)
    args = ap.parse_args()
    failed = 0
    print(f"lattice N = {args.n_particles}")
    print(f"{'kernel':<13} {'n':>6} {'max|rho-1|':>12} {'mean rho-1':>12} {'neighbours':>10}  check")
    with tempfile.TemporaryDirectory() as tmp:
        for kernel in args.kernels.split(","):
            for n in [float(x) for x in args.neighbours.split(",")]:
                out = Path(tmp) / f"{kernel}_{n:g}"
                ct.run(
                    "problems/partition_of_unity.toml",
                    out,
                    {
                        "initial_conditions.generator": "lattice",
                        "initial_conditions.n_particles": args.n_particles,
                        "sph.kernel": kernel,
                        "sph.neighbours.n": n,
                        "sph.h_tolerance": 1e-8,
                    },
                    threads=args.threads,
                )
                with h5py.File(out / "snapshot_0000.hdf5") as f:
                    rho = f["PartType0/Density"][:]
                    nc = f["PartType0/NeighbourCount"][:]
                err = np.abs(rho - 1).max()
                bound = bound_for(n) if kernel == "wendland_c4" else None
                verdict = "" if bound is None else ("PASS" if err < bound else "FAIL")
                failed += verdict == "FAIL"
                print(f"{kernel:<13} {n:>6g} {err:>12.3e} {np.mean(rho) - 1:>12.3e} {nc.mean():>10.1f}  {verdict}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
