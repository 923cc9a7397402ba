//! Reader for Crazyflie uSD binary logs (event-based format, versions 1 and 2).
//!
//! The format (see `CRAZYFLIE.md` of the design notes, "uSD card log format"): a header
//! with the event definitions, then records `u16 id, timestamp, packed values` up to a
//! 4-byte CRC-32 trailer. [`Log::parse`] checks the CRC and the structure and returns every
//! event as named `f64` columns with `u64` timestamps; each column keeps its on-card
//! [`VarType`]. `f64` holds every value of every on-card type exactly, so nothing is lost.
//!
//! What it cannot do: recover data after an unknown event id (the format has no record
//! length, so the rest of the file is unreadable), or stream files larger than memory.
//! Version-1 timestamps are `u32` and are kept as written (the format notes give no unit
//! for them; version 2 is microseconds since boot).
//!
//! [`writer::LogWriter`] writes the same format; tests use it to make synthetic logs.

#![deny(missing_docs)]
#![forbid(unsafe_code)]

mod error;
mod partial;
pub mod writer;

pub use error::LogError;
pub use partial::{Damage, Partial};

use std::path::Path;

/// Magic byte at the start of every log.
pub const MAGIC: u8 = 0xBC;
/// Event id that marks the fixed-frequency event.
pub const FIXED_FREQUENCY_ID: u16 = 0xFFFF;
/// Size of the CRC-32 trailer in bytes.
pub const CRC_LEN: usize = 4;

/// On-card type of one logged variable (the letter in `name(T)`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum VarType {
    /// `B`: u8.
    U8,
    /// `b`: i8.
    I8,
    /// `H`: u16.
    U16,
    /// `h`: i16.
    I16,
    /// `I`: u32.
    U32,
    /// `i`: i32.
    I32,
    /// `f`: IEEE-754 binary32.
    F32,
    /// `e`: IEEE-754 binary16.
    F16,
}

impl VarType {
    /// Parses a type letter.
    pub fn from_char(c: char) -> Option<Self> {
        Some(match c {
            'B' => Self::U8,
            'b' => Self::I8,
            'H' => Self::U16,
            'h' => Self::I16,
            'I' => Self::U32,
            'i' => Self::I32,
            'f' => Self::F32,
            'e' => Self::F16,
            _ => return None,
        })
    }

    /// The type letter used in the header.
    pub fn as_char(self) -> char {
        match self {
            Self::U8 => 'B',
            Self::I8 => 'b',
            Self::U16 => 'H',
            Self::I16 => 'h',
            Self::U32 => 'I',
            Self::I32 => 'i',
            Self::F32 => 'f',
            Self::F16 => 'e',
        }
    }

    /// Size of one value in bytes.
    pub fn size(self) -> usize {
        match self {
            Self::U8 | Self::I8 => 1,
            Self::U16 | Self::I16 | Self::F16 => 2,
            Self::U32 | Self::I32 | Self::F32 => 4,
        }
    }

    /// Decodes one little-endian value. `bytes` must hold exactly [`VarType::size`] bytes;
    /// otherwise the result is NaN (the parser never passes a wrong length).
    fn decode(self, bytes: &[u8]) -> f64 {
        match (self, bytes) {
            (Self::U8, [a]) => f64::from(*a),
            (Self::I8, [a]) => f64::from(*a as i8),
            (Self::U16, [a, b]) => f64::from(u16::from_le_bytes([*a, *b])),
            (Self::I16, [a, b]) => f64::from(i16::from_le_bytes([*a, *b])),
            (Self::F16, [a, b]) => f16_to_f64(u16::from_le_bytes([*a, *b])),
            (Self::U32, [a, b, c, d]) => f64::from(u32::from_le_bytes([*a, *b, *c, *d])),
            (Self::I32, [a, b, c, d]) => f64::from(i32::from_le_bytes([*a, *b, *c, *d])),
            (Self::F32, [a, b, c, d]) => f64::from(f32::from_le_bytes([*a, *b, *c, *d])),
            _ => f64::NAN,
        }
    }
}

/// Converts an IEEE-754 binary16 bit pattern to f64 (exact: every half is a double).
pub fn f16_to_f64(h: u16) -> f64 {
    let sign = if h & 0x8000 != 0 { -1.0 } else { 1.0 };
    let exp = i32::from((h >> 10) & 0x1F);
    let frac = f64::from(h & 0x03FF);
    match exp {
        0 => sign * frac * 2f64.powi(-24),
        31 if frac == 0.0 => sign * f64::INFINITY,
        31 => f64::NAN,
        e => sign * (1.0 + frac / 1024.0) * 2f64.powi(e - 15),
    }
}

/// One variable of an event definition.
#[derive(Debug, Clone, PartialEq)]
pub struct VarDef {
    /// Full name as logged, `group.name` (e.g. `gyro.x`).
    pub name: String,
    /// On-card type.
    pub ty: VarType,
}

/// One event definition from the header.
#[derive(Debug, Clone, PartialEq)]
pub struct EventDef {
    /// Event id (0xFFFF = fixed-frequency event).
    pub id: u16,
    /// Event name (e.g. `fixedFrequency`, `estPose`).
    pub name: String,
    /// Variables in payload order.
    pub vars: Vec<VarDef>,
}

impl EventDef {
    /// Payload size of one record in bytes (without id and timestamp).
    pub fn payload_size(&self) -> usize {
        self.vars.iter().map(|v| v.ty.size()).sum()
    }
}

/// All records of one event, column-wise.
#[derive(Debug, Clone, PartialEq)]
pub struct Event {
    /// The definition from the header.
    pub def: EventDef,
    /// Timestamp of each record (µs since boot in version 2).
    pub timestamps: Vec<u64>,
    /// One column per variable, same order as `def.vars`, each as long as `timestamps`.
    pub columns: Vec<Vec<f64>>,
}

impl Event {
    /// Event name.
    pub fn name(&self) -> &str {
        &self.def.name
    }

    /// Number of records.
    pub fn len(&self) -> usize {
        self.timestamps.len()
    }

    /// True when the event has no records.
    pub fn is_empty(&self) -> bool {
        self.timestamps.is_empty()
    }

    /// Index of the variable `group.name`.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.def.vars.iter().position(|v| v.name == name)
    }

    /// The column of variable `group.name`, if present.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.index_of(name)
            .and_then(|i| self.columns.get(i))
            .map(Vec::as_slice)
    }

    /// The column of variable `group.name`, or [`LogError::MissingColumn`].
    pub fn get(&self, name: &str) -> Result<&[f64], LogError> {
        self.column(name).ok_or_else(|| LogError::MissingColumn {
            event: self.def.name.clone(),
            name: name.to_string(),
        })
    }

    /// On-card type of variable `group.name`.
    pub fn var_type(&self, name: &str) -> Option<VarType> {
        self.index_of(name)
            .and_then(|i| self.def.vars.get(i))
            .map(|v| v.ty)
    }

    /// Timestamps in seconds relative to `t0_us` (may be negative).
    pub fn times_s(&self, t0_us: u64) -> Vec<f64> {
        self.timestamps
            .iter()
            .map(|&t| (t as f64 - t0_us as f64) * 1e-6)
            .collect()
    }

    /// Writes the event as CSV: a `timestamp` column then one column per variable.
    /// Values are printed in the shortest form that parses back to the same on-card
    /// value (f32/f16 columns as the shortest f32 decimal), so the CSV is lossless.
    pub fn write_csv<W: std::io::Write>(&self, w: W) -> Result<(), csv::Error> {
        let mut wr = csv::Writer::from_writer(w);
        let mut header = vec!["timestamp".to_string()];
        header.extend(self.def.vars.iter().map(|v| v.name.clone()));
        wr.write_record(&header)?;
        let mut row: Vec<String> = Vec::with_capacity(header.len());
        for (i, t) in self.timestamps.iter().enumerate() {
            row.clear();
            row.push(t.to_string());
            for (col, var) in self.columns.iter().zip(&self.def.vars) {
                row.push(
                    col.get(i)
                        .map_or_else(String::new, |&v| format_value(var.ty, v)),
                );
            }
            wr.write_record(&row)?;
        }
        wr.flush()?;
        Ok(())
    }
}

/// Options for [`Log::parse_with`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ParseOptions {
    /// Reject the file when the CRC-32 trailer does not match (default true).
    pub verify_crc: bool,
}

impl Default for ParseOptions {
    fn default() -> Self {
        Self { verify_crc: true }
    }
}

/// A parsed uSD log.
#[derive(Debug, Clone, PartialEq)]
pub struct Log {
    /// Format version (1 or 2).
    pub version: u16,
    /// Events in header order (events with no records are kept, empty).
    pub events: Vec<Event>,
    /// The CRC stored in the trailer.
    pub crc: u32,
}

/// Byte reader over the record region that reports offsets in errors.
struct Cursor<'a> {
    bytes: &'a [u8],
    pos: usize,
}

impl<'a> Cursor<'a> {
    fn remaining(&self) -> usize {
        self.bytes.len().saturating_sub(self.pos)
    }

    fn take(&mut self, n: usize, what: &'static str) -> Result<&'a [u8], LogError> {
        let start = self.pos;
        let end = start.checked_add(n).filter(|&e| e <= self.bytes.len());
        match end.and_then(|e| self.bytes.get(start..e)) {
            Some(s) => {
                self.pos = start + n;
                Ok(s)
            }
            None => Err(LogError::Truncated {
                offset: start,
                what,
                needed: n,
                available: self.remaining(),
            }),
        }
    }

    fn u16(&mut self, what: &'static str) -> Result<u16, LogError> {
        let s = self.take(2, what)?;
        Ok(u16::from_le_bytes([s[0], s[1]]))
    }

    fn cstr(&mut self, what: &'static str) -> Result<(usize, String), LogError> {
        let start = self.pos;
        let rest = self.bytes.get(start..).unwrap_or(&[]);
        let Some(nul) = rest.iter().position(|&b| b == 0) else {
            return Err(LogError::Truncated {
                offset: start,
                what,
                needed: rest.len() + 1,
                available: rest.len(),
            });
        };
        let s = std::str::from_utf8(&rest[..nul]).map_err(|_| LogError::BadName {
            offset: start,
            what,
            reason: "not valid UTF-8",
        })?;
        self.pos = start + nul + 1;
        Ok((start, s.to_string()))
    }
}

impl Log {
    /// Reads and parses a log file (CRC verified).
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, LogError> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|source| LogError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(&bytes)
    }

    /// Parses a log held in memory, verifying the CRC.
    ///
    /// When the CRC does not match, the structure is still parsed first so that a
    /// truncated file or an unknown event id is reported as such (with its offset);
    /// only a structurally valid file with a wrong CRC gives [`LogError::CrcMismatch`].
    pub fn parse(bytes: &[u8]) -> Result<Self, LogError> {
        Self::parse_with(bytes, ParseOptions::default())
    }

    /// Parses a log with the given options.
    pub fn parse_with(bytes: &[u8], opts: ParseOptions) -> Result<Self, LogError> {
        if bytes.is_empty() {
            return Err(LogError::Empty);
        }
        if bytes[0] != MAGIC {
            return Err(LogError::BadMagic { found: bytes[0] });
        }
        // Header fields are checked against the whole file first, so a file cut inside
        // its header says so; the CRC trailer is split off afterwards.
        let body_len = bytes.len().saturating_sub(CRC_LEN);
        let mut cur = Cursor { bytes, pos: 1 };
        let version = cur.u16("format version")?;
        if version != 1 && version != 2 {
            return Err(LogError::UnsupportedVersion { offset: 1, version });
        }
        if bytes.len() < 5 + CRC_LEN {
            return Err(LogError::Truncated {
                offset: bytes.len().min(5),
                what: "header and CRC trailer",
                needed: 5 + CRC_LEN,
                available: bytes.len(),
            });
        }
        let body = &bytes[..body_len];
        let trailer = &bytes[body_len..];
        let stored = u32::from_le_bytes([trailer[0], trailer[1], trailer[2], trailer[3]]);
        let computed = crc32fast::hash(body);

        let structure = Self::parse_body(body, version, stored, false).map(|(log, _)| log);
        match structure {
            Ok(log) if !opts.verify_crc || stored == computed => Ok(log),
            Ok(_) => Err(LogError::CrcMismatch {
                offset: body_len,
                stored,
                computed,
            }),
            Err(e) => Err(e),
        }
    }

    /// Parses header and records; with `lenient`, a record that cannot be read ends the
    /// log there (returned as the damage) instead of failing it. Header errors always fail.
    pub(crate) fn parse_body(
        body: &[u8],
        version: u16,
        crc: u32,
        lenient: bool,
    ) -> Result<(Self, Option<Damage>), LogError> {
        let mut cur = Cursor {
            bytes: body,
            pos: 3,
        };
        let n_events = cur.u16("event count")?;
        let mut events: Vec<Event> = Vec::new();
        for _ in 0..n_events {
            let def_offset = cur.pos;
            let id = cur.u16("event id in header")?;
            let (_, name) = cur.cstr("event name")?;
            let n_vars = cur.u16("variable count")?;
            let mut vars = Vec::new();
            for _ in 0..n_vars {
                let (off, spec) = cur.cstr("variable name")?;
                vars.push(parse_var_spec(off, &spec)?);
            }
            if events.iter().any(|e| e.def.id == id) {
                return Err(LogError::DuplicateEventId {
                    offset: def_offset,
                    id,
                });
            }
            let n = vars.len();
            events.push(Event {
                def: EventDef { id, name, vars },
                timestamps: Vec::new(),
                columns: vec![Vec::new(); n],
            });
        }
        let ts_len = if version == 1 { 4 } else { 8 };
        let mut record = 0usize;
        let mut damage = None;
        while cur.remaining() > 0 {
            let rec_offset = cur.pos;
            let rec = Self::record(&mut cur, &mut events, ts_len, record);
            match rec {
                Ok(()) => record += 1,
                Err(error) if lenient => {
                    damage = Some(Damage {
                        offset: rec_offset,
                        records_read: record,
                        error,
                    });
                    break;
                }
                Err(e) => return Err(e),
            }
        }
        Ok((
            Log {
                version,
                events,
                crc,
            },
            damage,
        ))
    }

    /// Reads one record at the cursor into its event (nothing is stored on failure).
    fn record(
        cur: &mut Cursor<'_>,
        events: &mut [Event],
        ts_len: usize,
        record: usize,
    ) -> Result<(), LogError> {
        {
            let rec_offset = cur.pos;
            let id = cur.u16("record event id")?;
            let Some(ev) = events.iter_mut().find(|e| e.def.id == id) else {
                return Err(LogError::UnknownEventId {
                    offset: rec_offset,
                    record,
                    id,
                });
            };
            let ts = cur.take(ts_len, "record timestamp")?;
            let t = match *ts {
                [a, b, c, d] => u64::from(u32::from_le_bytes([a, b, c, d])),
                [a, b, c, d, e, f, g, h] => u64::from_le_bytes([a, b, c, d, e, f, g, h]),
                _ => 0,
            };
            let payload = cur.take(ev.def.payload_size(), "record payload")?;
            let mut at = 0usize;
            for (var, col) in ev.def.vars.iter().zip(ev.columns.iter_mut()) {
                let sz = var.ty.size();
                col.push(var.ty.decode(payload.get(at..at + sz).unwrap_or(&[])));
                at += sz;
            }
            ev.timestamps.push(t);
        }
        Ok(())
    }

    /// The event called `name`, if present.
    pub fn event(&self, name: &str) -> Option<&Event> {
        self.events.iter().find(|e| e.def.name == name)
    }

    /// The event called `name`, or [`LogError::MissingEvent`].
    pub fn get_event(&self, name: &str) -> Result<&Event, LogError> {
        self.event(name).ok_or_else(|| LogError::MissingEvent {
            name: name.to_string(),
            available: self
                .events
                .iter()
                .map(|e| e.def.name.as_str())
                .collect::<Vec<_>>()
                .join(", "),
        })
    }

    /// Looks a variable up by `group.name` in any event; returns the first event that
    /// has it and the column.
    pub fn column(&self, name: &str) -> Option<(&Event, &[f64])> {
        self.events
            .iter()
            .find_map(|e| e.column(name).map(|c| (e, c)))
    }

    /// Writes one CSV per event (`<stem>_<event>.csv`) into `dir`; returns the paths.
    pub fn write_csv_dir(
        &self,
        dir: impl AsRef<Path>,
        stem: &str,
    ) -> Result<Vec<std::path::PathBuf>, LogError> {
        let dir = dir.as_ref();
        let mut out = Vec::new();
        for ev in &self.events {
            let safe: String = ev
                .def
                .name
                .chars()
                .map(|c| {
                    if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                        c
                    } else {
                        '_'
                    }
                })
                .collect();
            let path = dir.join(format!("{stem}_{safe}.csv"));
            let f = std::fs::File::create(&path).map_err(|e| LogError::Csv {
                path: path.clone(),
                message: e.to_string(),
            })?;
            ev.write_csv(std::io::BufWriter::new(f))
                .map_err(|e| LogError::Csv {
                    path: path.clone(),
                    message: e.to_string(),
                })?;
            out.push(path);
        }
        Ok(out)
    }
}

/// Shortest decimal text of a value that parses back to the same on-card value.
fn format_value(ty: VarType, v: f64) -> String {
    match ty {
        // Every f32 and f16 value is an f32; the shortest f32 text round-trips it.
        VarType::F32 | VarType::F16 => (v as f32).to_string(),
        _ => v.to_string(),
    }
}

/// Splits `name(T)` into a [`VarDef`].
fn parse_var_spec(offset: usize, spec: &str) -> Result<VarDef, LogError> {
    let bad = || LogError::BadVarSpec {
        offset,
        spec: spec.to_string(),
    };
    let inner = spec.strip_suffix(')').ok_or_else(bad)?;
    let open = inner.rfind('(').ok_or_else(bad)?;
    let (name, ty) = (&inner[..open], &inner[open + 1..]);
    let mut chars = ty.chars();
    let (Some(ch), None) = (chars.next(), chars.next()) else {
        return Err(bad());
    };
    if name.is_empty() {
        return Err(bad());
    }
    let ty = VarType::from_char(ch).ok_or_else(|| LogError::BadTypeChar {
        offset,
        spec: spec.to_string(),
        ch,
    })?;
    Ok(VarDef {
        name: name.to_string(),
        ty,
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn f16_known_values() {
        assert_eq!(f16_to_f64(0x3C00), 1.0);
        assert_eq!(f16_to_f64(0xC000), -2.0);
        assert_eq!(f16_to_f64(0x7BFF), 65504.0);
        assert_eq!(f16_to_f64(0x0001), 2f64.powi(-24));
        assert_eq!(f16_to_f64(0x3555), 0.333251953125);
        assert!(f16_to_f64(0x7C00).is_infinite());
        assert!(f16_to_f64(0x7E00).is_nan());
    }

    #[test]
    fn var_spec_parsing() {
        let v = parse_var_spec(7, "gyro.x(f)").unwrap();
        assert_eq!(v.name, "gyro.x");
        assert_eq!(v.ty, VarType::F32);
        assert!(matches!(
            parse_var_spec(7, "gyro.x(q)"),
            Err(LogError::BadTypeChar {
                offset: 7,
                ch: 'q',
                ..
            })
        ));
        assert!(matches!(
            parse_var_spec(7, "gyro.x"),
            Err(LogError::BadVarSpec { .. })
        ));
        assert!(matches!(
            parse_var_spec(7, "gyro.x(ff)"),
            Err(LogError::BadVarSpec { .. })
        ));
        assert!(matches!(
            parse_var_spec(7, "(f)"),
            Err(LogError::BadVarSpec { .. })
        ));
        for c in "BbHhIife".chars() {
            assert_eq!(VarType::from_char(c).unwrap().as_char(), c);
        }
    }
}
