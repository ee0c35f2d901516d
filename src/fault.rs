//! Fault injection for the tests of failure handling: `CONSPH_FAULT=SITE:RANK`
//! makes the named site fail on that rank (for example
//! `snapshot_write:1`), so that a test can check that every rank stops with
//! one message and nothing half-written is left. Unset, it costs one
//! environment lookup per site visit (sites are per snapshot, not per
//! particle).

/// Whether `site` should fail on `rank`.
pub fn injected(site: &str, rank: usize) -> bool {
    match std::env::var("CONSPH_FAULT") {
        Ok(v) => v
            .split(',')
            .any(|f| f.split_once(':') == Some((site, rank.to_string().as_str()))),
        Err(_) => false,
    }
}
