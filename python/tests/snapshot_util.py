"""Helpers for reading snapshot attributes in the tests."""

from __future__ import annotations

import h5py
import numpy as np

from consph.snapshot import attr_value

CONV = "Conversion factor to CGS (not including cosmological corrections)"
G_CGS = 6.6743e-8  # CODATA 2018
N_SMALL = 4096  # particles in the small test snapshots
N_NEIGH = 128  # their neighbour number
PC_CM, MSUN_G = 3.086e18, 1.989e33  # the cgs case's units

#: name -> --set overrides for the small snapshots (all halton, N = 4096, n = 128).
CASES = {
    "periodic": {},
    "open": {"initial_conditions.boundary": "open"},
    "cgs": {"units.length_cm": PC_CM, "units.mass_g": MSUN_G},
}
#: further cases, used by test_brute_force only.
KERNEL_CASES = {k: {"sph.kernel": k} for k in ("wendland_c2", "wendland_c6")}


#: An HDF5 attribute as a plain Python value (bytes -> str, 1-elem -> scalar):
#: the package's attribute reader.
value = attr_value


def number(attr) -> float:
    """A numeric attribute, also when stored as TOML text ("128")."""
    v = value(attr)
    return float(v.strip('"')) if isinstance(v, str) else float(v)


def text(attr) -> str:
    """A string attribute, also when stored as quoted TOML text ('"halton"')."""
    return str(value(attr)).strip().strip('"')


def attr_dtype(obj, name):
    """The on-disk dtype of attribute *name* of *obj*."""
    return obj.attrs.get_id(name).dtype


def box_volume(f: h5py.File) -> float:
    """Volume of the particles' box: ``initial_conditions.box_size`` or BoxSize."""
    params = f["Parameters"].attrs
    if "initial_conditions.box_size" in params:
        raw = value(params["initial_conditions.box_size"])
        box = np.asarray([float(s) for s in str(raw).strip("[]").split(",")]
                         if isinstance(raw, str) else raw, dtype=float)
    else:
        box = np.asarray(f["Header"].attrs["BoxSize"], dtype=float)
    return float(np.prod(box)) if box.size == 3 else float(box.reshape(-1)[0]) ** 3


def units(f: h5py.File) -> dict:
    """L, M, V, T (cgs) from /Units."""
    u = f["Units"].attrs
    return {"L": number(u["UnitLength_in_cm"]), "M": number(u["UnitMass_in_g"]),
            "V": number(u["UnitVelocity_in_cm_per_s"]), "T": number(u["UnitTime_in_s"])}


def by_id(ids, *arrays):
    """Sort *arrays* by particle ID; returns (sorted ids, sorted arrays...)."""
    order = np.argsort(ids, kind="stable")
    return (np.asarray(ids)[order],) + tuple(np.asarray(a)[order] for a in arrays)
