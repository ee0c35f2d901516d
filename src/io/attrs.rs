//! Small helpers for HDF5 attributes: numbers, arrays, and fixed-length
//! strings (readers such as GADGET's and some yt versions fail on
//! variable-length ones).

use hdf5::types::{FixedAscii, FixedUnicode};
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

/// Writes a fixed-length string attribute, sized to the smallest of a few
/// widths that holds it: ASCII when it is ASCII (what GADGET-era readers
/// expect), else UTF-8 (h5py returns the bytes; `.decode()` gives the text).
pub fn string(loc: &Location, name: &str, s: &str) -> Result<()> {
    let width = [16, 64, 256, 1024, 4096]
        .into_iter()
        .find(|&w| s.len() <= w)
        .unwrap_or(4096);
    match (s.is_ascii(), width) {
        (true, 16) => fixed::<FixedAscii<16>>(loc, name, s),
        (true, 64) => fixed::<FixedAscii<64>>(loc, name, s),
        (true, 256) => fixed::<FixedAscii<256>>(loc, name, s),
        (true, 1024) => fixed::<FixedAscii<1024>>(loc, name, s),
        (true, _) => fixed::<FixedAscii<4096>>(loc, name, s),
        (false, 16) => fixed::<FixedUnicode<16>>(loc, name, s),
        (false, 64) => fixed::<FixedUnicode<64>>(loc, name, s),
        (false, 256) => fixed::<FixedUnicode<256>>(loc, name, s),
        (false, 1024) => fixed::<FixedUnicode<1024>>(loc, name, s),
        (false, _) => fixed::<FixedUnicode<4096>>(loc, name, s),
    }
}

/// Fixed-length string types built from text.
trait FromText: hdf5::H5Type + Sized {
    fn from_text(s: &str) -> std::result::Result<Self, String>;
}

impl<const N: usize> FromText for FixedAscii<N> {
    fn from_text(s: &str) -> std::result::Result<Self, String> {
        FixedAscii::from_ascii(s.as_bytes()).map_err(|e| e.to_string())
    }
}

impl<const N: usize> FromText for FixedUnicode<N> {
    fn from_text(s: &str) -> std::result::Result<Self, String> {
        s.parse()
            .map_err(|e: hdf5::types::StringError| e.to_string())
    }
}

fn fixed<T: FromText>(loc: &Location, name: &str, s: &str) -> Result<()> {
    scalar(loc, name, T::from_text(s).map_err(hdf5::Error::from)?)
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
/// variable-length). A fixed-length string is read at a width that holds
/// it (HDF5 would silently cut it to a narrower one).
pub fn read_attr_string(loc: &Location, name: &str) -> Option<String> {
    let a = loc.attr(name).ok()?;
    let stored = a.dtype().map_or(0, |t| t.size());
    macro_rules! try_fixed {
        ($($n:literal),*) => {$(
            if stored <= $n {
                if let Ok(v) = a.read_scalar::<FixedAscii<$n>>() {
                    return Some(v.as_str().to_string());
                }
            }
        )*};
    }
    try_fixed!(16, 64, 256, 1024, 4096);
    macro_rules! try_unicode {
        ($($n:literal),*) => {$(
            if stored <= $n {
                if let Ok(v) = a.read_scalar::<FixedUnicode<$n>>() {
                    return Some(v.as_str().to_string());
                }
            }
        )*};
    }
    try_unicode!(16, 64, 256, 1024, 4096);
    if let Ok(v) = a.read_scalar::<hdf5::types::VarLenUnicode>() {
        return Some(v.as_str().to_string());
    }
    a.read_scalar::<hdf5::types::VarLenAscii>()
        .ok()
        .map(|v| v.as_str().to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strings_of_every_width_read_back_whole() {
        let dir = std::env::temp_dir().join(format!("consph_attrs_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("strings.h5");
        let f = hdf5::File::create(&path).unwrap();
        let texts = [
            "short",
            &"a".repeat(40),
            &"b".repeat(300),
            "ρ > 1e-13 g/cm³",
        ];
        for (k, t) in texts.iter().enumerate() {
            string(&f, &format!("s{k}"), t).unwrap();
        }
        for (k, t) in texts.iter().enumerate() {
            assert_eq!(read_attr_string(&f, &format!("s{k}")).as_deref(), Some(*t));
        }
        drop(f);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
