#!/usr/bin/env python3
"""Full-size validation of the hydrodynamics: Sod and Sedov at about 100k
particles against their exact solutions, conservation, and one rank
against two on a short Sod.

1. problems/sod.toml (104 976 particles) to t = 0.2: the density error
   L1 over 0.5 <= x <= 1.5 (must be <= 0.025), the shock, contact and
   rarefaction head within one smoothing length of the exact positions, the
   median velocity and pressure of the middle half of the post-shock
   plateau within 5 % of u* = 0.841 and P* = 0.294; plots in OUT/sod.png.
2. problems/sedov.toml (48^3 = 110 592 particles, glass start) to t = 0.05:
   the blast energy at t = 0 to 1e-12, the shock radius within 5 % of
   xi (E t^2 / rho0)^(1/5) (+4.3 % measured on 2 ranks), the peak
   compression >= 2.0; plots in OUT/sedov.png.
3. Both: momentum conserved to 1e-12 of its scale sum m |v| (Sedov: 3e-6,
   see docs/hydrodynamics.md), total energy to 1e-3; the wall time per step.
4. The Sod tube for 20 steps on 1 rank x 2 threads and on 2 ranks x 1
   thread: every field matched by ParticleIDs identical bit for bit.

Prints the figures; exits non-zero when a check fails. The test suite runs
the same checks at reduced sizes (python/tests/test_hydro.py).

    .venv/bin/python scripts/validation/validate_hydro.py [--out DIR] [--skip-ranks]
"""

from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path

import numpy as np

from consph import tools as ct
from consph.validation import sedov as validate_sedov
from consph.validation import sod as validate_sod

ROOT = Path(__file__).resolve().parents[1]


def conservation(out: Path) -> tuple[float, float, float, int]:
    """Momentum and energy drift (consph_tools.conservation), the mean wall
    time per step, and the number of steps."""
    rows = ct.read_diagnostics(out)
    per_step = float(np.mean([r["wall_step"] for r in rows[1:]]))
    return (*ct.conservation(out), per_step, len(rows) - 1)


def check(ok: bool, text: str) -> bool:
    print(("  pass  " if ok else "  FAIL  ") + text)
    return ok


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=ROOT / "output" / "validate_hydro")
    ap.add_argument("--skip-ranks", action="store_true", help="skip the 1 vs 2 rank check")
    args = ap.parse_args()
    out = args.out
    ok = True

    print("== Sod, 104 976 particles, t = 0.2")
    secs = ct.run(ROOT / "problems" / "sod.toml", out / "sod")
    snap = validate_sod.load(out / "sod" / "snapshot_0002.hdf5")
    r = validate_sod.analyse_snapshot(snap)
    validate_sod.plot(snap, r, out / "sod.png")
    ok &= check(r["L1"] <= 0.025, f"L1 = {r['L1']:.4f} (<= 0.025)")
    for name, f in r["features"].items():
        ok &= check(abs(f["offset_in_h"]) <= 1.0,
                    f"{name}: {f['measured']:.4f} vs {f['exact']:.4f}, "
                    f"{f['offset_in_h']:+.2f} H")
    pl = r["plateau"]
    ok &= check(abs(pl["u_rel"]) <= 0.05, f"plateau u = {pl['u_median']:.4f} ({pl['u_rel']:+.2%})")
    ok &= check(abs(pl["p_rel"]) <= 0.05, f"plateau P = {pl['p_median']:.4f} ({pl['p_rel']:+.2%})")
    p, e, step, n = conservation(out / "sod")
    ok &= check(p <= 1e-12, f"momentum drift {p:.2e} of its scale (<= 1e-12)")
    ok &= check(e <= 1e-3, f"energy drift {e:.2e} (<= 1e-3)")
    print(f"  {n} steps, {step:.3f} s per step, {secs:.1f} s in all")

    print("== Sedov, 110 592 particles, t = 0.05")
    secs = ct.run(ROOT / "problems" / "sedov.toml", out / "sedov")
    snap = validate_sedov.load(out / "sedov" / "snapshot_0001.hdf5")
    s = validate_sedov.analyse_snapshot(snap)
    validate_sedov.plot(snap, s, out / "sedov.png")
    ok &= check(abs(s["R_rel_error"]) <= 0.05,
                f"shock radius {s['R_measured']:.4f} vs {s['R_exact']:.4f} "
                f"({s['R_rel_error']:+.2%})")
    ok &= check(s["peak_compression"] >= 2.0,
                f"peak compression {s['peak_compression']:.3f} (>= 2.0)")
    dep = validate_sedov.deposited_energy(out / "sedov" / "snapshot_0000.hdf5")
    ok &= check(abs(dep["rel_error"]) <= 1e-12,
                f"blast energy at t = 0: {dep['deposited']:.15g} of E = {dep['E']:g}")
    p, e, step, n = conservation(out / "sedov")
    # On the glass start the individual steps leave 9.9e-7 (2 ranks, measured;
    # docs/hydrodynamics.md, "The Sedov start"); a lattice hid it by symmetry.
    ok &= check(p <= 3e-6, f"momentum drift {p:.2e} of its scale (<= 3e-6)")
    ok &= check(e <= 1e-3, f"energy drift {e:.2e} (<= 1e-3)")
    print(f"  {n} steps, {step:.3f} s per step, {secs:.1f} s in all")

    if not args.skip_ranks:
        print("== Sod for 20 steps, 1 rank x 2 threads against 2 ranks x 1 thread")
        mpirun = shutil.which("mpirun")
        one, two = out / "sod_1rank", out / "sod_2ranks"
        # 20 steps: the end time of step 20 of the full run.
        sets = {"time.end": ct.step_row(out / "sod", 20)["time"],
                "output.snapshot_times": []}
        ct.run(ROOT / "problems" / "sod.toml", one, sets, threads=2)
        ct.run(ROOT / "problems" / "sod.toml", two, sets, threads=1, mpirun=f"{mpirun} -n 2")
        fields = ("Coordinates", "Velocities", "InternalEnergy", "Density",
                  "SmoothingLength", "Pressure", "PartitionOfUnity", "NeighbourCount")
        same = not ct.differing_fields(one / "snapshot_0001.hdf5", two / "snapshot_0001.hdf5",
                                       fields)
        steps = len(ct.read_diagnostics(one)) - 1
        ok &= check(same, f"{steps} steps: every field identical bit for bit, rows in the "
                          "same order")
    print("\nall checks passed" if ok else "\nSOME CHECKS FAILED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
