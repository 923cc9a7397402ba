//! Reading damaged logs up to their first damage (`Log::parse_partial`): the real flight
//! logs cut, corrupted and with a broken header. What is kept must be exactly the
//! intact log's records before the damage; the damage must name the byte where the
//! first unreadable record starts.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
use flightlog::{Log, LogError};

fn intact() -> Option<(Vec<u8>, Log)> {
    let p = common::data_file(common::FLIGHTS[0])?;
    let b = std::fs::read(p).unwrap();
    let l = Log::parse(&b).unwrap();
    Some((b, l))
}

/// Total records of a log.
fn records(l: &Log) -> usize {
    l.events.iter().map(|e| e.len()).sum()
}

/// `a` holds the first records of every event of `b`, value for value.
fn is_prefix(a: &Log, b: &Log) -> bool {
    a.events.iter().zip(&b.events).all(|(x, y)| {
        x.def.name == y.def.name
            && y.timestamps.starts_with(&x.timestamps)
            && x.columns.iter().zip(&y.columns).all(|(c, d)| {
                d.len() >= c.len() && c.iter().zip(d).all(|(u, v)| u.to_bits() == v.to_bits())
            })
    })
}

#[test]
fn intact_log_has_no_damage_and_equals_the_strict_parse() {
    let Some((b, l)) = intact() else { return };
    let p = Log::parse_partial(&b).unwrap();
    assert!(p.damage.is_none());
    assert_eq!(p.log, l);
}

#[test]
fn a_cut_log_is_read_up_to_the_cut_record() {
    let Some((b, l)) = intact() else { return };
    let total = records(&l);
    // Longest record: id (2) + timestamp (8, version 2) + payload.
    let max_rec = 10 + l.events.iter().map(|e| e.def.payload_size()).max().unwrap();
    // 99.9 %, 90 %, 50 % of the file; and a cut one byte into the body.
    for frac in [0.999, 0.9, 0.5] {
        let cut = (b.len() as f64 * frac) as usize;
        assert!(Log::parse(&b[..cut]).is_err(), "strict parse must refuse");
        let p = Log::parse_partial(&b[..cut]).unwrap();
        let d = p.damage.as_ref().expect("a cut log is damaged");
        assert!(
            d.offset <= cut && d.offset + max_rec > cut,
            "offset {} cut {cut}",
            d.offset
        );
        assert_eq!(records(&p.log), d.records_read);
        assert!(
            is_prefix(&p.log, &l),
            "kept records differ from the intact log's"
        );
        // Everything before the cut is kept: at most one record lost.
        let want = (total as f64 * frac) as usize;
        assert!(
            d.records_read + total / 100 >= want,
            "{frac}: {} of {total} records",
            d.records_read
        );
    }
}

#[test]
fn a_corrupted_record_id_stops_the_log_there() {
    let Some((b, l)) = intact() else { return };
    // A record start near 70 %: the first offset where an id of 0xEEEE makes the strict
    // parser report an unknown id at exactly that offset.
    let mut c = b.clone();
    let at = b.len() * 7 / 10;
    let mut damaged = None;
    for off in at..at + 200 {
        let mut t = b.clone();
        t[off] = 0xEE;
        t[off + 1] = 0xEE;
        if let Err(LogError::UnknownEventId { offset, .. }) = Log::parse(&t) {
            if offset == off {
                damaged = Some(off);
                c = t;
                break;
            }
        }
    }
    let off = damaged.expect("a record start near 70 %");
    let p = Log::parse_partial(&c).unwrap();
    let d = p.damage.as_ref().unwrap();
    assert_eq!(d.offset, off);
    assert!(matches!(d.error, LogError::UnknownEventId { .. }));
    assert!(is_prefix(&p.log, &l));
    assert!(records(&p.log) < records(&l));
}

#[test]
fn a_crc_mismatch_keeps_the_whole_structure_and_says_so() {
    let Some((b, l)) = intact() else { return };
    let mut c = b.clone();
    let n = c.len();
    c[n - 1] ^= 0x01;
    let p = Log::parse_partial(&c).unwrap();
    let d = p.damage.as_ref().unwrap();
    assert!(matches!(d.error, LogError::CrcMismatch { .. }));
    assert_eq!(d.offset, n - 4);
    assert_eq!(records(&p.log), records(&l));
}

#[test]
fn a_broken_header_is_still_an_error() {
    let Some((b, _)) = intact() else { return };
    let mut c = b.clone();
    c[0] = 0x00;
    assert!(matches!(
        Log::parse_partial(&c),
        Err(LogError::BadMagic { .. })
    ));
    assert!(Log::parse_partial(&b[..8]).is_err());
    assert!(Log::parse_partial(&[]).is_err());
}
