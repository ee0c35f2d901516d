"""The SPH kernels of consph (src/kernel/), their 3D normalisation and their
line-of-sight projection.

Every kernel is written with support radius H (W = 0 for r >= H):
W(r, H) = sigma / H^3 f(q), q = r / H, with (Dehnen & Aly 2012, MNRAS 425,
1068, Table 1, 3D; Wendland 1995, Adv. Comput. Math. 4, 389):

=============  ======================================================  ==============
kernel         f(q)                                                    sigma
=============  ======================================================  ==============
cubic_spline   1 - 6q^2 + 6q^3 (q < 1/2); 2(1 - q)^3 (1/2 <= q < 1)    8 / pi
wendland_c2    (1 - q)^4 (1 + 4q)                                      21 / (2 pi)
wendland_c4    (1 - q)^6 (1 + 6q + 35q^2/3)                            495 / (32 pi)
wendland_c6    (1 - q)^8 (1 + 8q + 25q^2 + 32q^3)                      1365 / (64 pi)
=============  ======================================================  ==============

so that int_0^H 4 pi r^2 W dr = 1. The projection F(s), s = R/H, is the
line-of-sight integral int W dz of the kernel of support 1, normalised so that
int_0^1 F(s) 2 pi s ds = 1 (a numerical table, 4001 points in s, 48-point
Gauss-Legendre in z): a particle of mass m and support H at projected
distance R deposits the column density m F(R/H) / H^2.

- :data:`KERNELS` -- name -> :class:`Kernel`; :func:`get` (refuses an unknown name);
- :func:`w` -- W(r, H); :func:`projected` -- F(s) of a kernel;
- :data:`SUPPORT_OVER_RESOLUTION` -- H/h with h = 2 sigma_W (Dehnen & Aly 2012,
  Table 1), for comparing neighbour numbers across kernels.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Callable

import numpy as np


def _cubic_spline(q):
    q = np.asarray(q, dtype=float)
    return np.where(q < 0.5, 1.0 - 6.0 * q * q + 6.0 * q ** 3,
                    2.0 * np.maximum(1.0 - q, 0.0) ** 3)


def _c2(q):
    q = np.minimum(np.asarray(q, dtype=float), 1.0)
    return (1.0 - q) ** 4 * (1.0 + 4.0 * q)


def _c4(q):
    q = np.minimum(np.asarray(q, dtype=float), 1.0)
    return (1.0 - q) ** 6 * (1.0 + 6.0 * q + 35.0 / 3.0 * q * q)


def _c6(q):
    q = np.minimum(np.asarray(q, dtype=float), 1.0)
    return (1.0 - q) ** 8 * (1.0 + 8.0 * q + 25.0 * q ** 2 + 32.0 * q ** 3)


@dataclass(frozen=True)
class Kernel:
    """One kernel: W(r, H) = sigma / H^3 f(r / H), support H."""

    name: str
    sigma: float
    f: Callable
    support_over_resolution: float

    def w(self, r, H):
        """W(r, H) (0 for r >= H)."""
        q = np.asarray(r, dtype=float) / np.asarray(H, dtype=float)
        return np.where(q < 1.0, self.sigma * self.f(q), 0.0) / np.asarray(H, dtype=float) ** 3

    def projected(self, s) -> np.ndarray:
        """F(s), s = R/H: see the module docstring (0 for s >= 1)."""
        table = _projected_table(self.name)
        x = np.minimum(np.asarray(s, dtype=float), 1.0) * (table.size - 1)
        i = np.minimum(x.astype(np.int64), table.size - 2)     # uniform table: direct index
        frac = x - i
        return (1.0 - frac) * table[i] + frac * table[i + 1]   # F(1) = 0


#: name -> Kernel (the names of consph's ``sph.kernel``).
KERNELS = {k.name: k for k in (
    Kernel("cubic_spline", 8.0 / math.pi, _cubic_spline, 1.825742),
    Kernel("wendland_c2", 21.0 / (2.0 * math.pi), _c2, 1.936492),
    Kernel("wendland_c4", 495.0 / (32.0 * math.pi), _c4, 2.207940),
    Kernel("wendland_c6", 1365.0 / (64.0 * math.pi), _c6, 2.449490),
)}

#: consph's default ``sph.kernel``.
DEFAULT = "wendland_c4"

#: Support over resolution scale, H/h with h = 2 sigma (Dehnen & Aly 2012,
#: MNRAS 425, 1068, Table 1, 3D).
SUPPORT_OVER_RESOLUTION = {name: k.support_over_resolution for name, k in KERNELS.items()}


def get(name: str | None) -> Kernel:
    """The kernel called *name* (None: the default, Wendland C4); ValueError
    naming the known ones for any other name."""
    name = DEFAULT if name is None else name
    if name not in KERNELS:
        raise ValueError(f"unknown kernel {name!r}; known: {', '.join(KERNELS)}")
    return KERNELS[name]


def w(r, H, kernel: str | None = None):
    """W(r, H) of *kernel* (default Wendland C4)."""
    return get(kernel).w(r, H)


def projected(s, kernel: str | None = None) -> np.ndarray:
    """F(s) of *kernel* (default Wendland C4): the normalised projection."""
    return get(kernel).projected(s)


@lru_cache(maxsize=None)
def _projected_table(name: str, n: int = 4001, n_gauss: int = 48) -> np.ndarray:
    f_q = KERNELS[name].f
    s = np.linspace(0.0, 1.0, n)
    zg, wg = np.polynomial.legendre.leggauss(n_gauss)
    zmax = np.sqrt(np.maximum(1.0 - s * s, 0.0))
    z = 0.5 * (zg[None, :] + 1.0) * zmax[:, None]
    f = 2.0 * (0.5 * zmax) * (f_q(np.sqrt(s[:, None] ** 2 + z * z)) * wg).sum(axis=1)
    g = 2.0 * math.pi * f * s
    norm = float(np.sum(0.5 * (g[1:] + g[:-1]) * np.diff(s)))
    return f / norm
