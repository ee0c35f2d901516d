"""Shared fixtures: the consph binary, and small snapshots made by running it.

Each case in snapshot_util.CASES (and KERNEL_CASES) is run once per session (on first use) into a
temporary directory; tests get a :class:`Case` with its paths and settings.
A missing binary or scene is a test *failure* with a clear message, never a
skip. Set ``CONSPH_BINARY`` to test another build.
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

# The consph package of this checkout (python/consph) comes first, before any
# installed copy (scripts/setup installs it editable into .venv); the
# processes the tests start (the scripts/ entry points, `python -c "import
# consph"`) get the same through PYTHONPATH.
PACKAGE_ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(PACKAGE_ROOT))
os.environ["PYTHONPATH"] = os.pathsep.join(
    [str(PACKAGE_ROOT)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p])

from consph import tools as ct  # noqa: E402
from snapshot_util import CASES, KERNEL_CASES, N_NEIGH, N_SMALL  # noqa: E402


@dataclass
class Case:
    """One run of the binary: its name, overrides, output dir and files."""

    name: str
    sets: dict
    out: Path
    n_particles: int = N_SMALL
    n_neigh: int = N_NEIGH

    @property
    def snapshot(self) -> Path:
        return self.out / "snapshot_0000.hdf5"

    @property
    def diagnostics(self) -> Path:
        return self.out / "diagnostics.csv"

    @property
    def is_open(self) -> bool:
        return self.sets.get("initial_conditions.boundary") == "open"


def pytest_configure(config):
    config.addinivalue_line("markers", "slow: runs the binary many times (minutes)")


@pytest.fixture(scope="session")
def binary() -> Path:
    """The consph binary; fails (not skips) when it is missing."""
    try:
        return ct.find_binary()
    except FileNotFoundError as err:
        pytest.fail(str(err), pytrace=False)


@pytest.fixture(scope="session")
def scene(binary) -> Path:
    """problems/partition_of_unity.toml; fails when it is missing."""
    if not ct.POU_SCENE.is_file():
        pytest.fail(f"scene {ct.POU_SCENE} is missing", pytrace=False)
    return ct.POU_SCENE


def small_sets(extra: dict) -> dict:
    """Overrides for a small halton snapshot, plus *extra*."""
    return {"initial_conditions.generator": "halton",
            "initial_conditions.n_particles": N_SMALL,
            "sph.neighbours.n": N_NEIGH, **extra}


@pytest.fixture(scope="session")
def make_case(scene, tmp_path_factory):
    """Factory: ``make_case(name)`` runs case *name* once and returns a Case."""
    done: dict[str, Case] = {}

    def make(name: str) -> Case:
        if name not in done:
            sets = small_sets({**CASES, **KERNEL_CASES}[name])
            out = tmp_path_factory.mktemp(f"case_{name}")
            ct.run(scene, out, sets, timeout=600)
            for path in (out / "snapshot_0000.hdf5", out / "diagnostics.csv"):
                assert path.is_file(), f"consph run wrote no {path.name} in {out}"
            done[name] = Case(name, sets, out)
        return done[name]

    return make


@pytest.fixture(scope="session", params=list(CASES))
def case(request, make_case) -> Case:
    """Each small snapshot case in turn."""
    return make_case(request.param)
