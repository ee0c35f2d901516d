"""The consph package (python/consph): loading a snapshot the binary wrote with
units, the kernels' normalisation against the papers' constants, and the
collapse maps projecting with the run's own kernel (``sph.kernel``)."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import h5py
import numpy as np
import pytest
from scipy.integrate import quad

import consph.collapse as ac
from consph import kernels
from synthetic import write_snapshot

#: The 3D normalisations sigma of W = sigma / H^3 f(r/H), support H, as the
#: papers give them: M4 cubic spline with H = 2h (Monaghan & Lattanzio 1985:
#: 1/(pi h^3) = 8/(pi H^3)); Wendland C2, C4, C6 (Wendland 1995; Dehnen & Aly
#: 2012, MNRAS 425, 1068, Table 1): 21/(2 pi), 495/(32 pi), 1365/(64 pi).
PAPER_SIGMA = {"cubic_spline": 8 / math.pi, "wendland_c2": 21 / (2 * math.pi),
               "wendland_c4": 495 / (32 * math.pi), "wendland_c6": 1365 / (64 * math.pi)}
#: The shapes f(q) as the papers write them (0 <= q < 1).
PAPER_SHAPE = {
    "cubic_spline": lambda q: 1 - 6 * q * q + 6 * q ** 3 if q < 0.5 else 2 * (1 - q) ** 3,
    "wendland_c2": lambda q: (1 - q) ** 4 * (1 + 4 * q),
    "wendland_c4": lambda q: (1 - q) ** 6 * (1 + 6 * q + 35 / 3 * q * q),
    "wendland_c6": lambda q: (1 - q) ** 8 * (1 + 8 * q + 25 * q * q + 32 * q ** 3),
}


def test_load_gives_arrays_with_units_in_a_fresh_interpreter(make_case):
    """``python -c "import consph; s = consph.load(...)"`` on a snapshot of the
    binary (the cgs case: length 1 pc, mass 1 Msun): Density in g/cm^3 equals
    the code value x UnitMass/UnitLength^3 and the dataset's own conversion
    factor; Coordinates in cm, Velocities in cm/s, the time in s; and
    ``consph.diagnostics`` gives rho_max of step 0 in g/cm^3, the snapshot's peak."""
    case = make_case("cgs")
    code = ("import json, consph; s = consph.load(%r); d = consph.diagnostics(%r); "
            "rho = s['Density']; "
            "x = s['Coordinates']; v = s['Velocities']; "
            "print(json.dumps({'rho_units': str(rho.units), 'rho': float(rho[0]), "
            "'rho_code': float(s.code('Density')[0]), 'x_units': str(x.units), "
            "'v_units': str(v.units), 'rho_g_cm3': float(rho.to('g/cm**3')[0]), "
            "'msun_per_pc3': float(rho.to('Msun/pc**3')[0]), 't_units': str(s.time.units), "
            "'kernel': s.kernel, 'rho_max_snapshot': float(rho.max()), "
            "'rho_max_diag': float(d.quantity('rho_max')[0]), "
            "'rho_max_units': str(d.quantity('rho_max').units), 'rows': len(d)}))"
            % (str(case.snapshot), str(case.out)))
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, proc.stderr
    got = json.loads(proc.stdout.strip().splitlines()[-1])
    with h5py.File(case.snapshot) as f:
        units = f["Units"].attrs
        length, mass = float(units["UnitLength_in_cm"]), float(units["UnitMass_in_g"])
        conv = float(f["PartType0/Density"].attrs[
            "Conversion factor to CGS (not including cosmological corrections)"])
        rho_code = float(f["PartType0/Density"][0])
    assert length == pytest.approx(3.086e18) and mass == pytest.approx(1.989e33)
    assert got["rho_units"] == "g/cm**3"
    assert got["x_units"] == "cm" and got["v_units"] == "cm/s" and got["t_units"] == "s"
    assert got["rho_code"] == rho_code
    assert got["rho"] == pytest.approx(rho_code * mass / length ** 3, rel=1e-14)
    assert got["rho"] == pytest.approx(rho_code * conv, rel=1e-14)
    assert got["rho_g_cm3"] == got["rho"]
    # 1 Msun/pc^3 = 1.989e33 / 3.086e18^3 g/cm^3 (the scene's own units), to unyt's constants.
    assert got["msun_per_pc3"] == pytest.approx(rho_code, rel=1e-3)
    assert got["kernel"] == "wendland_c4"
    assert got["rows"] >= 1
    # diagnostics.csv with units: rho_max of step 0 is the snapshot's peak density.
    assert got["rho_max_units"] == "g/cm**3"
    assert got["rho_max_diag"] == pytest.approx(got["rho_max_snapshot"], rel=1e-12)


@pytest.mark.parametrize("name", list(PAPER_SIGMA))
def test_kernel_normalisation_integrates_to_one(name):
    """int_0^1 4 pi q^2 sigma f(q) dq = 1 with the papers' sigma and f, and
    the package's kernel is that one (sigma, f, and W(r, H) = sigma/H^3 f)."""
    f = PAPER_SHAPE[name]
    total, _ = quad(lambda q: 4 * math.pi * q * q * PAPER_SIGMA[name] * f(q), 0, 1,
                    points=[0.5], epsabs=1e-14, epsrel=1e-13)
    assert total == pytest.approx(1.0, rel=1e-12)
    k = kernels.get(name)
    assert k.sigma == pytest.approx(PAPER_SIGMA[name], rel=1e-15)
    q = np.linspace(0, 0.999, 1001)
    assert np.allclose(k.f(q), [f(v) for v in q], rtol=1e-13, atol=1e-15)
    H = 0.37
    assert np.allclose(k.w(q * H, H), PAPER_SIGMA[name] * k.f(q) / H ** 3, rtol=1e-14)
    assert k.w(1.2 * H, H) == 0.0
    # The projection: normalised in 2D, and F(0) = 2 int_0^1 W(z) dz.
    s = np.linspace(0.0, 1.0, 200001)
    assert np.trapezoid(2 * np.pi * s * k.projected(s), s) == pytest.approx(1.0, abs=1e-5)
    f0, _ = quad(lambda z: 2 * PAPER_SIGMA[name] * f(z), 0, 1, points=[0.5])
    assert float(k.projected(0.0)) == pytest.approx(f0, rel=1e-4)


def test_unknown_kernel_is_refused():
    with pytest.raises(ValueError, match="unknown kernel 'quintic'"):
        kernels.get("quintic")


def c6_snapshot(path, kernel: bytes):
    """One particle of mass 0.25 and support H = 0.4 at the origin, written as a
    snapshot of a run with ``sph.kernel`` = *kernel*."""
    write_snapshot(path, 0.0, [[0.0, 0.0, 0.0]], 0.25, Density=[1.0], SmoothingLength=[0.4])
    with h5py.File(path, "a") as f:
        f.create_group("Parameters").attrs["sph.kernel"] = np.bytes_(kernel)
    return path


def test_collapse_maps_of_a_wendland_c6_run_use_c6(tmp_path):
    """The face-on map of an isolated particle of a Wendland C6 run: its column
    density integrates to the particle's mass and its central pixel is
    m F_C6(0) / H^2 (F(0) = 2 int_0^1 W(z) dz with C6's constants), not C4's."""
    m, H, pixels = 0.25, 0.4, 65
    half = 1.1 * H   # the support spans 59 pixels: analytic weights at pixel centres
    extent = (-half, half, -half, half)
    f0 = {}
    for name in ("wendland_c4", "wendland_c6"):
        f0[name] = quad(lambda z: 2 * PAPER_SIGMA[name] * PAPER_SHAPE[name](z), 0, 1)[0]
    assert f0["wendland_c6"] / f0["wendland_c4"] == pytest.approx(1.2409, abs=1e-4)  # C6 is 24 % higher
    maps = {}
    for name in ("wendland_c4", "wendland_c6"):
        snap = ac.load_snapshot(c6_snapshot(tmp_path / f"{name}.hdf5", name.encode()))
        assert snap["kernel"] == name
        sigma, ext = ac.column_density_map(snap, "z", pixels, extent)
        area = (ext[1] - ext[0]) * (ext[3] - ext[2]) / sigma.size
        assert sigma.sum() * area == pytest.approx(m, rel=7.5e-7)   # measured 2.0e-7 (C4), 2.5e-7 (C6)
        centre = sigma[pixels // 2, pixels // 2]
        assert centre == pytest.approx(m * f0[name] / H ** 2, rel=3.6e-7)   # measured 9.5e-8 (C4), 1.2e-7 (C6)
        maps[name] = sigma
    c4, c6 = (maps[k][pixels // 2, pixels // 2] for k in ("wendland_c4", "wendland_c6"))
    assert c6 / c4 == pytest.approx(f0["wendland_c6"] / f0["wendland_c4"], rel=1e-4)
    # A run without sph.kernel maps with consph's default, Wendland C4.
    path = write_snapshot(tmp_path / "default.hdf5", 0.0, [[0.0, 0.0, 0.0]], m,
                          Density=[1.0], SmoothingLength=[H])
    sigma, _ = ac.column_density_map(ac.load_snapshot(path), "z", pixels, extent)
    assert np.array_equal(sigma, maps["wendland_c4"])


def test_scripts_are_entry_points_that_import_the_package():
    """No file under scripts/ imports another script (every shared piece is
    in the consph package), and no test puts scripts/ on sys.path."""
    import ast
    from consph import tools as ct
    scripts = sorted((ct.REPO / "scripts").rglob("*.py"))
    stems = {p.stem for p in scripts}
    assert {"analyse_collapse", "validate_sod", "accuracy_cost", "bench_evrard"} <= stems
    bad = []
    for path in scripts:
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name.split(".")[0] for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module.split(".")[0]]
            bad += [f"{path.relative_to(ct.REPO)}: imports {n}" for n in names if n in stems]
        if "sys.path" in path.read_text():
            bad.append(f"{path.relative_to(ct.REPO)}: edits sys.path")
    for path in sorted((ct.REPO / "python" / "tests").glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if (isinstance(node, ast.Call) and ast.unparse(node.func).startswith("sys.path.")
                    and "scripts" in ast.unparse(node).lower()):
                bad.append(f"{path.name}:{node.lineno}: puts scripts/ on sys.path")
    assert not bad, "\n".join(bad)
