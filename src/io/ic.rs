//! Initial conditions from an HDF5 file in the snapshot layout (a consph
//! snapshot, or a GADGET/SWIFT-style file): `/PartType0/Coordinates` is
//! required; `ParticleIDs` (else 1 … N), `Masses` (else `MassTable[0]`),
//! `Velocities`, `InternalEnergy` and `SmoothingLength` (a first guess for
//! the h solve) are read when present.

use super::{read_attr_f64s, read_attr_string};
use crate::math::Vec3;
use crate::particles::Particles;
use hdf5::File;
use std::path::Path;

/// What an IC file holds.
pub struct IcFile {
    /// The particles.
    pub parts: Particles,
    /// `Header/BoxSize` as three edges, when present.
    pub box_size: Option<Vec3>,
    /// The boundary recorded by a consph snapshot (`Header/Periodic`).
    pub periodic: Option<bool>,
}

/// Reads an IC file; errors name the file and the dataset at fault.
pub fn read_ic(path: &Path) -> Result<IcFile, String> {
    let shown = path.display();
    if !path.exists() {
        return Err(format!("initial conditions file {shown} does not exist"));
    }
    let f = File::open(path).map_err(|e| format!("cannot open {shown} as HDF5: {e}"))?;
    let g = f
        .group("PartType0")
        .map_err(|_| format!("{shown}: no group /PartType0 (gas particles)"))?;
    let coords = g
        .dataset("Coordinates")
        .map_err(|_| format!("{shown}: no dataset /PartType0/Coordinates"))?;
    let shape = coords.shape();
    if shape.len() != 2 || shape[1] != 3 {
        return Err(format!(
            "{shown}: /PartType0/Coordinates has shape {shape:?}, expected N × 3"
        ));
    }
    let n = shape[0];
    let read_f64 = |name: &str| -> Result<Option<Vec<f64>>, String> {
        if !g.link_exists(name) {
            return Ok(None);
        }
        let ds = g
            .dataset(name)
            .map_err(|e| format!("{shown}: {name}: {e}"))?;
        let v = ds
            .read_raw::<f64>()
            .map_err(|e| format!("{shown}: cannot read /PartType0/{name} as numbers: {e}"))?;
        Ok(Some(v))
    };
    let check_len = |name: &str, v: &Vec<f64>, per: usize| {
        if v.len() != n * per {
            Err(format!(
                "{shown}: /PartType0/{name} has {} values, expected {} for N = {n}",
                v.len(),
                n * per
            ))
        } else {
            Ok(())
        }
    };
    let as_vec3 =
        |v: Vec<f64>| -> Vec<Vec3> { v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect() };
    let pos = as_vec3(read_f64("Coordinates")?.unwrap_or_default());
    let vel = match read_f64("Velocities")? {
        Some(v) => {
            check_len("Velocities", &v, 3)?;
            as_vec3(v)
        }
        None => vec![[0.0; 3]; n],
    };
    let mass = match read_f64("Masses")? {
        Some(v) => {
            check_len("Masses", &v, 1)?;
            v
        }
        None => {
            let table = f
                .group("Header")
                .ok()
                .and_then(|h| read_attr_f64s(&h, "MassTable"))
                .unwrap_or_default();
            match table.first() {
                Some(&m) if m > 0.0 => vec![m; n],
                _ => {
                    return Err(format!(
                        "{shown}: no /PartType0/Masses and no positive Header/MassTable[0]"
                    ))
                }
            }
        }
    };
    let u = match read_f64("InternalEnergy")? {
        Some(v) => {
            check_len("InternalEnergy", &v, 1)?;
            v
        }
        None => vec![0.0; n],
    };
    let id = if g.link_exists("ParticleIDs") {
        let v = g
            .dataset("ParticleIDs")
            .and_then(|d| d.read_raw::<u64>())
            .map_err(|e| format!("{shown}: cannot read /PartType0/ParticleIDs: {e}"))?;
        if v.len() != n {
            return Err(format!(
                "{shown}: /PartType0/ParticleIDs has {} entries, expected {n}",
                v.len()
            ));
        }
        v
    } else {
        (1..=n as u64).collect()
    };
    let mut parts = Particles::new(id, pos, vel, mass, u);
    if let Some(h) = read_f64("SmoothingLength")? {
        check_len("SmoothingLength", &h, 1)?;
        parts.h = h
            .into_iter()
            .map(|x| if x.is_finite() && x > 0.0 { x } else { 0.0 })
            .collect();
    }
    let header = f.group("Header").ok();
    let box_size = header
        .as_ref()
        .and_then(|h| read_attr_f64s(h, "BoxSize"))
        .and_then(|v| match v.len() {
            1 => Some([v[0]; 3]),
            3 => Some([v[0], v[1], v[2]]),
            _ => None,
        });
    let periodic = header
        .as_ref()
        .and_then(|h| read_attr_f64s(h, "Periodic"))
        .and_then(|v| v.first().map(|&x| x != 0.0))
        .or_else(|| {
            let p = f.group("Parameters").ok()?;
            read_attr_string(&p, "initial_conditions.boundary").map(|s| s == "periodic")
        });
    Ok(IcFile {
        parts,
        box_size,
        periodic,
    })
}

/// The number of gas particles in an IC file, from the shape of
/// `/PartType0/Coordinates`, without reading the data.
pub fn count_particles(path: &Path) -> Result<u64, String> {
    let shown = path.display();
    let f = File::open(path).map_err(|e| format!("cannot open {shown} as HDF5: {e}"))?;
    let shape = f
        .dataset("PartType0/Coordinates")
        .map_err(|_| format!("{shown}: no dataset /PartType0/Coordinates"))?
        .shape();
    match shape.as_slice() {
        [n, 3] => Ok(*n as u64),
        _ => Err(format!(
            "{shown}: /PartType0/Coordinates has shape {shape:?}, expected N × 3"
        )),
    }
}
