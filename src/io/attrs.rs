//! Small helpers for HDF5 attributes: numbers, arrays, and fixed-length
//! strings (readers such as GADGET's and some yt versions fail on
//! variable-length ones).

use hdf5::types::FixedAscii;
use hdf5::{Location, Result};

/// Writes a scalar attribute.
pub fn scalar<T: hdf5::H5Type>(loc: &Location, name: &str, v: T) -> Result<()> {
    loc.new_attr::<T>().create(name)?.write_scalar(&v)
}

/// Writes a 1-D array attribute.
pub fn array<T: hdf5::H5Type>(loc: &Location, name: &str, v: &[T]) -> Result<()> {
    loc.new_attr_builder().with_data(v).create(name)?;
    Ok(())
}

/// Writes a fixed-length ASCII string attribute, sized to the smallest of a
/// few widths that holds it; non-ASCII characters become '?'.
pub fn string(loc: &Location, name: &str, s: &str) -> Result<()> {
    let ascii: String = s
        .chars()
        .map(|c| if c.is_ascii() { c } else { '?' })
        .collect();
    macro_rules! put {
        ($n:literal) => {{
            let v = FixedAscii::<$n>::from_ascii(ascii.as_bytes())
                .map_err(|e| hdf5::Error::from(e.to_string()))?;
            return scalar(loc, name, v);
        }};
    }
    match ascii.len() {
        0..=16 => put!(16),
        17..=64 => put!(64),
        65..=256 => put!(256),
        257..=1024 => put!(1024),
        _ => put!(4096),
    }
}

/// Reads a numeric attribute as f64 values (scalar or array).
pub fn read_attr_f64s(loc: &Location, name: &str) -> Option<Vec<f64>> {
    let a = loc.attr(name).ok()?;
    if a.ndim() == 0 {
        a.read_scalar::<f64>().ok().map(|v| vec![v])
    } else {
        a.read_raw::<f64>().ok()
    }
}

/// Reads a string attribute (fixed-length, any of the widths above, or
/// variable-length).
pub fn read_attr_string(loc: &Location, name: &str) -> Option<String> {
    let a = loc.attr(name).ok()?;
    macro_rules! try_fixed {
        ($($n:literal),*) => {$(
            if let Ok(v) = a.read_scalar::<FixedAscii<$n>>() {
                return Some(v.as_str().to_string());
            }
        )*};
    }
    try_fixed!(16, 64, 256, 1024, 4096);
    if let Ok(v) = a.read_scalar::<hdf5::types::VarLenUnicode>() {
        return Some(v.as_str().to_string());
    }
    a.read_scalar::<hdf5::types::VarLenAscii>()
        .ok()
        .map(|v| v.as_str().to_string())
}
