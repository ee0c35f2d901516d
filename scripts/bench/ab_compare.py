#!/usr/bin/env python3
"""Compare two roots of scripts/bench/ab_runs.sh: every snapshot of every case
bit for bit (consph.tools.hdf5_differences) and diagnostics.csv without its
wall_* columns. One line per case; exit status 1 on any difference.

  scripts/bench/ab_compare.py OLDROOT NEWROOT [--traffic-ok]

--traffic-ok: a case whose only differing column is bytes_sent is reported
but not counted (a change that shrinks what ranks send, e.g. records without
the fields of an absent physics family)."""

import argparse
import filecmp
import sys
from pathlib import Path

from consph.tools import hdf5_differences, read_diagnostics


def same(x, y) -> bool:
    """Equal values, NaN equal to NaN (e_pot on unsynchronised rows, the M0
    columns of a scene without densities)."""
    return x == y or (isinstance(x, float) and isinstance(y, float) and x != x and y != y)


def rows(path: Path) -> list[dict]:
    return [{k: v for k, v in r.items() if not k.startswith("wall_")}
            for r in read_diagnostics(path)]


def compare(a: Path, b: Path, traffic_ok: bool) -> tuple[str, bool]:
    """The verdict line of case `a` against `b`, and whether it counts as a
    difference."""
    if not b.is_dir():
        return f"{a.name}: missing in {b.parent}", True
    msgs = []
    snaps = sorted(a.glob("snapshot_*.hdf5"))
    if [p.name for p in snaps] != sorted(p.name for p in b.glob("snapshot_*.hdf5")):
        msgs.append("the snapshot lists differ")
    for s in snaps:
        t = b / s.name
        if t.exists() and not filecmp.cmp(s, t, shallow=False):
            d = hdf5_differences(s, t)
            if d:
                msgs.append(f"{s.name}: {d[:6]}")
    note = ""
    if (a / "diagnostics.csv").exists():
        ra, rb = rows(a), rows(b)
        cols = sorted({k for x, y in zip(ra, rb) for k in set(x) | set(y)
                       if not same(x.get(k), y.get(k))})
        if len(ra) != len(rb):
            cols.append("the row count")
        if cols == ["bytes_sent"] and traffic_ok:
            note = " (bytes_sent differs)"
        elif cols:
            msgs.append(f"diagnostics.csv differs in {cols}")
    verdict = "IDENTICAL" + note if not msgs else "DIFFERENT " + "; ".join(msgs)
    return f"{a.name}: {len(snaps)} snapshots, {verdict}", bool(msgs)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old", type=Path)
    ap.add_argument("new", type=Path)
    ap.add_argument("--traffic-ok", action="store_true",
                    help="a bytes_sent-only difference does not count")
    args = ap.parse_args()
    bad = False
    for case in sorted(d for d in args.old.iterdir() if d.is_dir()):
        line, differs = compare(case, args.new / case.name, args.traffic_ok)
        print(line)
        bad |= differs
    return int(bad)


if __name__ == "__main__":
    sys.exit(main())
