"""scripts/bench/bench_reference.py (issue 20's table) at its ``--quick``
size: one Sod row runs (with a key of ``--set`` on top), and its printed and
CSV figures are finite and agree with the run's own diagnostics.csv. No wall
time is asserted."""

from __future__ import annotations

import csv
import math
import subprocess
import sys
from pathlib import Path

import h5py

from consph import tools as ct
from consph.validation import sod

#: The script of this checkout (python/tests/ -> ../..), run as a program.
SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "bench" / "bench_reference.py"
FIELDS = ("wall", "cpu", "updates", "us_per_update", "step_us_per_update", "loop_pairs_per_s_core",
          "force_pairs_per_s_core_min", "h_iterations", "step_seconds", "l1",
          "ratio_us", "ratio_updates", "ratio_l1")


def test_quick_sod_row(tmp_path):
    table = tmp_path / "bench.csv"
    proc = ct.call([sys.executable, str(SCRIPT), "--quick", "--rows", "sod200",
                    "--threads", "1", "--out", str(tmp_path / "runs"), "--csv", str(table),
                    "--set", "sph.h_tolerance=1e-5"], timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert "Sod, n = 200" in proc.stdout and "us per update" in proc.stdout, proc.stdout
    with open(table) as fh:
        (row,) = list(csv.DictReader(fh))
    r = {k: float(row[k]) for k in FIELDS}
    assert all(math.isfinite(v) and v > 0 for v in r.values()), row
    assert int(row["particles"]) == 13122 and float(row["end"]) == 0.02, row
    # At t_end 0.02 the reference's longest step is 0.02 / 2 = 0.01.
    assert float(row["max_dt"]) == 0.01, row

    # --set reached the run (the table's rows leave the tolerance at 1e-6).
    with h5py.File(ct.snapshot_paths(tmp_path / "runs" / "sod200")[-1]) as f:
        assert f["Parameters"].attrs["sph.h_tolerance"] == 1e-5
    diag = ct.read_diagnostics(tmp_path / "runs" / "sod200")
    updates = sum(d["n_active"] for d in diag[1:])
    assert r["updates"] == updates and int(row["steps"]) == len(diag) - 1
    assert r["us_per_update"] == 1e6 * r["wall"] / updates
    assert r["step_seconds"] == sum(d["wall_step"] for d in diag)
    shares = [float(row[k]) for k in row if k.startswith("share_") and k != "share_other"]
    assert all(s >= 0.0 for s in shares), row
    # The stage timers nest in the step's: measured sum 0.9997 here, 0.9990
    # at worst over the four --quick rows (the untimed rest 1e-3, bound 3x).
    assert 0.997 <= sum(shares) <= 1.0 + 1e-9, row
    assert abs(sum(shares) + float(row["share_other"]) - 1.0) < 1e-12
    # The L1 error of the script is the validator's on the last snapshot
    # (measured 0.0129 at 13 122 particles, t = 0.02; bound at 3x).
    assert r["l1"] == sod.analyse(ct.snapshot_paths(tmp_path / "runs" / "sod200")[-1])["L1"]
    assert r["l1"] < 0.039, r
    assert r["ratio_l1"] == r["l1"] / 0.0083 and r["ratio_updates"] == updates / 6.7e6


def test_bad_row_is_refused(tmp_path):
    proc = subprocess.run([sys.executable, str(SCRIPT), "--rows", "sod999"],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and "sod999" in proc.stderr, proc.stderr


def test_bad_set_is_refused(tmp_path):
    proc = subprocess.run([sys.executable, str(SCRIPT), "--rows", "sod200", "--set", "h_tolerance"],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and "KEY=VALUE" in proc.stderr, proc.stderr
