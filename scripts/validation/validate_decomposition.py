#!/usr/bin/env python3
"""Full-size checks and figures of the domain decomposition (docs/design.md §4).

1. The partition-of-unity scene (N = 64^3, n = 256) and a 100k-particle
   Plummer sphere in its open box, on 1, 2, 3 and 4 ranks: Density,
   SmoothingLength, NeighbourCount and PartitionOfUnity matched by
   ParticleIDs must be identical bit for bit, the rows in the same order,
   and the most loaded rank must do at most 1.10x the mean work.
2. Speed: the density stage at N = 64^3, n = 256 on 1 rank x 2 threads
   against 2 ranks x 1 thread, as a ratio of wall times measured in this run.
3. Traffic: the share of a step spent on halos and migration, and the bytes
   sent per step, over drifting steps of the Plummer sphere on 2 ranks
   (its particles move with their equilibrium velocities and change rank).

Prints the figures; exits non-zero when a check fails. The test suite runs
the same checks at reduced sizes (python/tests/test_mpi_ranks.py).

    .venv/bin/python scripts/validation/validate_decomposition.py [--ranks 1 2 3 4]
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
from pathlib import Path


from consph import tools as ct

FIELDS = ("Density", "SmoothingLength", "NeighbourCount", "PartitionOfUnity")
PLUMMER = {"initial_conditions.generator": "plummer",
           "initial_conditions.n_particles": 100_000,
           "initial_conditions.boundary": "open",
           "sph.neighbours.n": 200}


def stage(row, name):
    return row.get(f"wall_{name}", 0.0)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--ranks", type=int, nargs="+", default=[1, 2, 3, 4])
    ap.add_argument("--out", type=Path, default=None, help="keep runs here")
    args = ap.parse_args()
    mpirun = shutil.which("mpirun")
    if mpirun is None:
        print("mpirun not found: run scripts/setup", file=sys.stderr)
        return 2
    root = args.out or Path(tempfile.mkdtemp(prefix="consph_decomp_"))
    ok = True
    scene = ct.POU_SCENE
    for label, sets in (("partition of unity, 64^3 halton, n = 256", {}),
                        ("Plummer sphere, 100k, n = 200, open box", PLUMMER)):
        print(f"\n== {label}")
        ref = None
        for ranks in args.ranks:
            out = root / f"{'pou' if not sets else 'plummer'}_{ranks}"
            threads = 2 if ranks == 1 else 1
            secs = ct.run(scene, out, sets, threads=threads,
                          mpirun=None if ranks == 1 else f"{mpirun} -n {ranks}")
            row = ct.step_row(out, 0)
            snap = out / "snapshot_0000.hdf5"
            diff = [] if ref is None else ct.differing_fields(ref, snap, FIELDS)
            ref = ref or snap
            bad = diff or row["imbalance"] > 1.10
            ok &= not bad
            print(f"  {ranks} rank(s) x {threads} thread(s): {secs:6.2f} s, "
                  f"density {stage(row, 'density'):6.3f} s, halo {stage(row, 'halo'):6.3f} s, "
                  f"pou {stage(row, 'pou'):6.3f} s, imbalance {row['imbalance']:.3f}, "
                  f"ghosts {int(row['ghosts'])}, halo rounds {int(row['halo_rounds'])}, "
                  f"{row['bytes_sent'] / 1e6:.1f} MB sent, "
                  + ("bit-identical to 1 rank" if not diff else f"DIFFERS: {diff}"))
    # Speed: the density stage (h solve and its halo) and the step.
    one, two = (ct.step_row(root / f"pou_{r}", 0) for r in (1, 2))
    dens1 = stage(one, "density") + stage(one, "halo") + stage(one, "tree")
    dens2 = stage(two, "density") + stage(two, "halo") + stage(two, "tree")
    print("\n== speed, N = 64^3, n = 256 (density stage = h solve + halo + trees)")
    print(f"  1 rank x 2 threads: density stage {dens1:.3f} s, step {one['wall_step']:.3f} s")
    print(f"  2 ranks x 1 thread: density stage {dens2:.3f} s, step {two['wall_step']:.3f} s")
    print(f"  ratio (2 ranks / 1 rank): density stage {dens2 / dens1:.3f}, "
          f"step {two['wall_step'] / one['wall_step']:.3f}")
    # Traffic over drifting steps.
    out = root / "plummer_drift_2"
    ct.run(scene, out, {**PLUMMER, "time.end": 0.5, "time.max_dt": 0.1}, threads=1,
           mpirun=f"{mpirun} -n 2")
    print("\n== traffic, Plummer 100k drifting on 2 ranks (per step)")
    for r in ct.read_diagnostics(out):
        share = (stage(r, "domain") + stage(r, "halo")) / r["wall_step"]
        print(f"  step {int(r['step'])}: {share * 100:5.1f} % of {r['wall_step']:.3f} s on "
              f"domain (keys, split, migration) + halo; {int(r['migrated'])} migrated, "
              f"{int(r['ghosts'])} ghosts, {r['bytes_sent'] / 1e6:.2f} MB sent, "
              f"imbalance {r['imbalance']:.3f}")
    print("\nall checks passed" if ok else "\nSOME CHECKS FAILED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
