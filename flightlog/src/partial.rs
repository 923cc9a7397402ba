//! Reading a damaged log up to its first damage ([`Log::parse_partial`]).

use crate::{Event, Log, LogError, ParseOptions};
use std::path::Path;

/// Where a damaged log stops being readable ([`Log::parse_partial`]).
#[derive(Debug)]
pub struct Damage {
    /// Byte offset of the first record that could not be read (for a CRC mismatch, the
    /// offset of the trailer).
    pub offset: usize,
    /// Records read before it.
    pub records_read: usize,
    /// Why it could not be read.
    pub error: LogError,
}

/// `damaged at byte N (the record there: why); read the M records before it`: the one
/// wording of every warning about a log read up to its damage (callers put the file name
/// in front). N is where the unreadable record starts; the error inside the brackets
/// names the byte of the field that failed, which may lie further in.
impl std::fmt::Display for Damage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "damaged at byte {} (the record there: {}); read the {} records before it",
            self.offset, self.error, self.records_read
        )
    }
}

/// A log read up to its first damage.
#[derive(Debug)]
pub struct Partial {
    /// What could be read.
    pub log: Log,
    /// The damage, or `None` for an intact file.
    pub damage: Option<Damage>,
}

impl Log {
    /// Parses a log that may be damaged: everything up to the first record that cannot
    /// be read is kept, and the damage (its byte offset, the records read before it, the
    /// error) is returned beside it. A file whose header is unreadable is still an error,
    /// and so is one with no readable record. A structurally complete file whose CRC does
    /// not match is returned whole, with the mismatch as its damage (the corrupted bytes
    /// cannot be located). An intact file gives no damage: the same log as [`Log::parse`].
    pub fn parse_partial(bytes: &[u8]) -> Result<Partial, LogError> {
        let strict = Self::parse(bytes);
        let err = match strict {
            Ok(log) => return Ok(Partial { log, damage: None }),
            Err(e) => e,
        };
        let (log, damage) = match err {
            LogError::CrcMismatch { offset, .. } => {
                let log = Self::parse_with(bytes, ParseOptions { verify_crc: false })?;
                let records_read = log.events.iter().map(Event::len).sum();
                (
                    log,
                    Some(Damage {
                        offset,
                        records_read,
                        error: err,
                    }),
                )
            }
            // Header damage (or a file too short to have one) cannot be read around.
            LogError::Empty | LogError::BadMagic { .. } | LogError::UnsupportedVersion { .. } => {
                return Err(err)
            }
            _ => {
                // A cut file has no trailer: read records over every byte.
                let Some(&[v0, v1]) = bytes.get(1..3) else {
                    return Err(err);
                };
                let version = u16::from_le_bytes([v0, v1]);
                let (log, damage) = Self::parse_body(bytes, version, 0, true)?;
                // Cut at a record boundary: every byte read, but no trailer.
                let damage = damage.or_else(|| {
                    Some(Damage {
                        offset: bytes.len(),
                        records_read: log.events.iter().map(Event::len).sum(),
                        error: err,
                    })
                });
                (log, damage)
            }
        };
        match damage {
            Some(d) if d.records_read == 0 => Err(d.error),
            damage => Ok(Partial { log, damage }),
        }
    }

    /// Reads a file with [`Log::parse_partial`].
    pub fn from_file_partial(path: impl AsRef<Path>) -> Result<Partial, LogError> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|source| LogError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse_partial(&bytes)
    }
}
