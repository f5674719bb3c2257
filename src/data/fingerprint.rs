//! Fingerprints of what a run reads and writes: the sha256 of a campaign, a data file or a
//! calibration file, as the results and calibration files record it.

use sha2::{Digest, Sha256};

/// The sha256 of `bytes` as lower-case hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    hex(&Sha256::digest(bytes))
}

/// `digest` as lower-case hex.
pub fn hex(digest: &[u8]) -> String {
    digest.iter().map(|b| format!("{b:02x}")).collect()
}
