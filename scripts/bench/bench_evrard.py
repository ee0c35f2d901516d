"""Time per step of the Evrard collapse with self-gravity and SPH, and the
share of each stage, at several neighbour numbers.

Runs problems/evrard.toml (default N = 100k) for a few steps from t = 0 at
each n and prints, per n, the mean wall time of a step after the first
(which solves every h from the first guess and walks the gravity tree
twice), the share of gravity (wall_gravity), of hydrodynamics (density, eos,
pou, force) and of the rest (domain, halo, tree, kicks, io), and the
gravity interactions and SPH pair interactions per particle per step.
Speeds are ratios measured in one run; nothing is asserted.

    .venv/bin/python scripts/bench/bench_evrard.py [--n-particles 100000]
        [--neighbours 64 400] [--steps 4] [--ranks 1|2] [--out DIR]
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

from consph import tools as ct

SCENE = ct.REPO / "problems" / "evrard.toml"
HYDRO = ("density", "eos", "switches", "pou", "force")


def measure(out: Path, n_particles: int, n: float, steps: int, ranks: int) -> dict:
    """Run `steps` steps at neighbour number `n`; the per-step figures."""
    overrides = {
        "initial_conditions.n_particles": n_particles,
        "sph.neighbours.n": n,
        # Far beyond a few steps: the run is cut by max_dt × steps.
        "time.max_dt": 1e-3,
        "time.end": steps * 1e-3,
        "output.snapshot_times": [],
    }
    mpirun = f"mpirun -n {ranks}" if ranks > 1 else None
    ct.run(SCENE, out, overrides, mpirun=mpirun, timeout=3600)
    rows = ct.read_diagnostics(out)[1:]
    wall = np.mean([r["wall_step"] for r in rows])
    share = lambda keys: np.mean(  # noqa: E731
        [sum(r.get(f"wall_{k}", 0.0) for k in keys) / r["wall_step"] for r in rows])
    return {
        "n": n,
        "steps": len(rows),
        "seconds_per_step": wall,
        "gravity_share": share(("gravity",)),
        "hydro_share": share(HYDRO),
        "gravity_per_particle": np.mean([r["gravity_interactions"] for r in rows]) / n_particles,
        "pairs_per_particle": np.mean([r["pair_interactions"] for r in rows]) / n_particles,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n-particles", type=int, default=100_000)
    ap.add_argument("--neighbours", type=float, nargs="+", default=[64, 400])
    ap.add_argument("--steps", type=int, default=4)
    ap.add_argument("--ranks", type=int, default=1)
    ap.add_argument("--out", type=Path, default=None)
    a = ap.parse_args()
    base = a.out or Path(tempfile.mkdtemp(prefix="bench_evrard_"))
    print(f"Evrard collapse, N = {a.n_particles}, {a.ranks} rank(s), "
          f"{a.steps} steps from t = 0 (the first is left out)")
    print(f"{'n':>6} {'s/step':>8} {'gravity':>8} {'hydro':>8} {'other':>8} "
          f"{'grav/part':>10} {'pairs/part':>10}")
    for n in a.neighbours:
        r = measure(base / f"n{n:g}", a.n_particles, n, a.steps, a.ranks)
        other = 1.0 - r["gravity_share"] - r["hydro_share"]
        print(f"{n:6g} {r['seconds_per_step']:8.3f} {r['gravity_share']:8.1%} "
              f"{r['hydro_share']:8.1%} {other:8.1%} {r['gravity_per_particle']:10.0f} "
              f"{r['pairs_per_particle']:10.0f}")


if __name__ == "__main__":
    main()
