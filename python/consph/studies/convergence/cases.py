"""What the convergence study runs (see :mod:`consph.studies.convergence`):
the problems with their particle numbers, the series (how n follows N and
which correction), and the neighbour number of each case.

Particle numbers are those the scenes' lattices allow: the Gresho slab and
the sound-wave box are cubic lattices with cubic cells (N = nx ny nz), the
Sod tube a pair of lattices (N = 18 k^3 in its 2 x 0.5 x 0.5 box).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ... import tools as ct

SCENES = {"gresho": ct.REPO / "problems" / "gresho.toml",
          "sound_wave": ct.REPO / "problems" / "sound_wave.toml",
          "sod": ct.REPO / "problems" / "sod.toml"}
#: The kernel of every case.
KERNEL = "wendland_c4"


@dataclass(frozen=True)
class Series:
    """How n follows N along one series, and the correction it runs."""

    name: str
    #: "fixed": n = n_ref at every N; "zhu": n = n_ref (N / N_ref)^(1/2).
    kind: str
    n_ref: float
    correction: str = "none"

    def n(self, n_particles: int, n_ref_particles: int) -> float:
        """The neighbour number at *n_particles* (rounded to 0.01); N_ref is
        the smallest N of the problem's sweep."""
        if self.kind == "fixed":
            return float(self.n_ref)
        return round(self.n_ref * math.sqrt(n_particles / n_ref_particles), 2)

    def label(self) -> str:
        """The legend text, e.g. ``n = 64`` or ``Zhu n_ref = 64, cspm``."""
        base = (f"n = {self.n_ref:g}" if self.kind == "fixed"
                else f"n = {self.n_ref:g} (N/N_ref)^1/2")
        return base if self.correction == "none" else f"{base}, {self.correction}"


#: The issue's six series.
SERIES = (Series("fixed64", "fixed", 64), Series("fixed200", "fixed", 200),
          Series("zhu64", "zhu", 64), Series("zhu128", "zhu", 128),
          Series("zhu64_cspm", "zhu", 64, "cspm"),
          Series("zhu64_cs", "zhu", 64, "consistent_shepard"))
SERIES_BY_NAME = {s.name: s for s in SERIES}


@dataclass(frozen=True)
class Problem:
    """One problem of the sweep: its scene, box and particle numbers."""

    name: str
    #: The box of every case (the scene's own unless overridden).
    box: tuple
    #: Particle numbers of the sweep, smallest first.
    particles: tuple
    #: Extra ``--set`` overrides of every case.
    sets: tuple = ()

    @property
    def scene(self):
        return SCENES[self.name]

    def overrides(self, n_particles: int, n: float, correction: str) -> dict:
        sets = {"initial_conditions.n_particles": int(n_particles),
                "initial_conditions.box_size": list(self.box),
                "sph.kernel": KERNEL, "sph.neighbours.n": n,
                "sph.correction": correction}
        sets.update(dict(self.sets))
        return sets


def slab_particles(cells, lz_cells_per_x: float) -> tuple:
    """Cubic-lattice particle numbers nx * nx * nz of a 1 x 1 x Lz slab for
    each nx in *cells*, nz = nx Lz (which must be whole)."""
    out = []
    for nx in cells:
        nz = nx * lz_cells_per_x
        if abs(nz - round(nz)) > 1e-9:
            raise ValueError(f"nx = {nx}: nz = nx Lz = {nz} is not whole")
        out.append(int(nx * nx * round(nz)))
    return tuple(out)


def wave_particles(cells) -> tuple:
    """Cubic-lattice particle numbers of the 1 x 1/4 x 1/4 box: 4 m^3 for
    m cells across its short sides (4 m along x)."""
    return tuple(4 * m ** 3 for m in cells)


def tube_particles(ks) -> tuple:
    """Particle numbers of the Sod tube's lattice pair: 18 k^3 (left cells
    4k per unit length)."""
    return tuple(18 * k ** 3 for k in ks)


def support_radius(n: float, n_particles: int, volume: float) -> float:
    """H of a uniform set: n = (4 pi / 3) H^3 N / V."""
    return (3.0 * n * volume / (4.0 * math.pi * n_particles)) ** (1.0 / 3.0)


def check_slab(problem: Problem, series) -> None:
    """The issue's condition on the Gresho slab: L_z at least 4 H of the
    largest-n case at the smallest N, so that the H cap (half the thinnest
    periodic side) never binds. Raises ValueError naming the numbers."""
    n_min = problem.particles[0]
    n_max = max(s.n(n_min, n_min) for s in series)
    lz = problem.box[2]
    h = support_radius(n_max, n_min, problem.box[0] * problem.box[1] * lz)
    if lz < 4.0 * h:
        raise ValueError(f"{problem.name}: L_z = {lz:g} is below 4 H = {4 * h:.4g} of "
                         f"n = {n_max:g} at N = {n_min}: the H cap would bind")


#: The full study. Gresho: 1 x 1 x 2 lattices nx^2 (2 nx), nx = 8 ... 26 (1024
#: ... 35152, 1.54 decades; L_z = 2 >= 4 H = 1.79 of n = 200 at N = 1024).
#: Sound wave: m = 8 ... 26 (2048 ... 70304, 1.54 decades; at N = 2048,
#: n = 200 needs H = 0.114, under the cap 0.125 of the 1/4 sides). Sod:
#: k = 8 ... 16 (9216 ... 73728; its thin side 0.5 caps H at 0.25, which
#: n = 200 needs N >= 9216 to stay under), the shock case beside them.
FULL = {
    "gresho": Problem("gresho", (1.0, 1.0, 2.0), slab_particles((8, 11, 15, 20, 26), 2)),
    "sound_wave": Problem("sound_wave", (1.0, 0.25, 0.25), wave_particles((8, 11, 15, 20, 26))),
    "sod": Problem("sod", (2.0, 0.5, 0.5), tube_particles((8, 10, 12, 14, 16))),
}
#: ``--quick``: small sizes and early ends, two problems, three series (the
#: test suite's, under two minutes).
QUICK = {
    "gresho": Problem("gresho", (1.0, 1.0, 2.0), slab_particles((8, 9, 10), 2),
                      (("time.end", 0.25),)),
    "sound_wave": Problem("sound_wave", (1.0, 0.25, 0.25), wave_particles((8, 9, 10)),
                          (("time.end", 0.3), ("output.snapshot_times", [0.1, 0.2]))),
}
QUICK_SERIES = ("fixed64", "zhu64", "zhu64_cspm")
