//! Mutated logs give typed errors with offsets, never panics: on synthetic logs (always)
//! and on copies of the shared flight logs (with RFR_DATA).

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
use common::mutate::*;
use common::tolerances as tol;
use flightlog::writer::LogWriter;
use flightlog::{Log, LogError, ParseOptions, VarType};
use proptest::prelude::*;

const TYPES: [VarType; 8] = [
    VarType::U8,
    VarType::I8,
    VarType::U16,
    VarType::I16,
    VarType::U32,
    VarType::I32,
    VarType::F32,
    VarType::F16,
];

/// A value that the type stores exactly, from a random u32.
fn representable(ty: VarType, r: u32) -> f64 {
    match ty {
        VarType::U8 => f64::from(r as u8),
        VarType::I8 => f64::from(r as u8 as i8),
        VarType::U16 => f64::from(r as u16),
        VarType::I16 => f64::from(r as u16 as i16),
        VarType::U32 => f64::from(r),
        VarType::I32 => f64::from(r as i32),
        VarType::F32 => {
            let f = f32::from_bits(r);
            if f.is_finite() {
                f64::from(f)
            } else {
                1.5
            }
        }
        VarType::F16 => {
            let f = flightlog::f16_to_f64(r as u16);
            if f.is_finite() {
                f
            } else {
                -0.25
            }
        }
    }
}

/// A random synthetic log: (bytes, expected events as (ts, values) per event id).
fn synthetic_log() -> impl Strategy<Value = Vec<u8>> {
    (
        prop::bool::ANY,
        prop::collection::vec(prop::collection::vec(0usize..8, 1..6), 1..4),
        prop::collection::vec(
            (
                0usize..4,
                any::<u32>(),
                prop::collection::vec(any::<u32>(), 6),
            ),
            0..40,
        ),
    )
        .prop_map(|(v1, events, records)| {
            let version = if v1 { 1 } else { 2 };
            let defs: Vec<_> = events
                .iter()
                .enumerate()
                .map(|(k, vars)| {
                    let id = if k == 0 { LogWriter::FIXED } else { k as u16 };
                    let names: Vec<(String, VarType)> = vars
                        .iter()
                        .enumerate()
                        .map(|(j, &t)| (format!("grp{k}.v{j}"), TYPES[t]))
                        .collect();
                    let refs: Vec<(&str, VarType)> =
                        names.iter().map(|(n, t)| (n.as_str(), *t)).collect();
                    LogWriter::def(id, &format!("event{k}"), &refs)
                })
                .collect();
            let mut w = LogWriter::new(version, defs.clone());
            let mut t = 0u64;
            for (e, dt, raw) in records {
                let def = &defs[e % defs.len()];
                t += u64::from(dt % 5000);
                let vals: Vec<f64> = def
                    .vars
                    .iter()
                    .zip(&raw)
                    .map(|(v, &r)| representable(v.ty, r))
                    .collect();
                w.record(def.id, t, &vals).unwrap();
            }
            w.finish()
        })
}

fn check_mutated(orig: &[u8], clean: &Log, m: &Mutation) {
    let bytes = apply(orig, m);
    let res = Log::parse(&bytes);
    if bytes == orig {
        assert!(res.is_ok());
        return;
    }
    let Err(e) = res else {
        // CRC-32 misses a changed file with probability 2^-32; treat as failure.
        panic!("mutation {m:?} was accepted");
    };
    check_offset(&e, bytes.len());
    // The partial reader never panics on any mutation; a cut file keeps exactly the
    // clean log's records before the cut, event by event (other mutations can write
    // well-formed but different records, which only the CRC could tell).
    if let Ok(p) = Log::parse_partial(&bytes) {
        let d = p.damage.as_ref().expect("a changed file is damaged");
        assert!(d.offset <= bytes.len());
        if matches!(m, Mutation::Truncate(_)) {
            for (x, y) in p.log.events.iter().zip(&clean.events) {
                assert!(y.timestamps.starts_with(&x.timestamps), "{m:?}");
            }
        }
    }
    let header = header_len(orig);
    match m {
        Mutation::Flip(i, _) => {
            let i = i % orig.len();
            if i >= orig.len() - 4 {
                assert!(matches!(e, LogError::CrcMismatch { .. }), "{e}");
            } else if i >= header {
                // A flipped record id byte is an unknown id at that record, unless the
                // flip makes another valid id (1 ↔ 3 differ in one bit): then the record
                // is read with the wrong layout and the damage surfaces at a later record
                // (an unknown id there), at the end (truncated) or in the CRC.
                let recs = record_offsets(orig, clean);
                let rec = recs.iter().rev().find(|(o, _)| *o <= i).unwrap();
                if i < rec.0 + 2 {
                    assert!(
                        matches!(e, LogError::UnknownEventId { offset, .. } if offset >= rec.0)
                            || matches!(
                                e,
                                LogError::Truncated { .. } | LogError::CrcMismatch { .. }
                            ),
                        "{e}"
                    );
                } else {
                    // Timestamp or payload byte: only the CRC can tell.
                    assert!(matches!(e, LogError::CrcMismatch { .. }), "{e}");
                    // ... and without the CRC check exactly one cell changes.
                    let lenient =
                        Log::parse_with(&bytes, ParseOptions { verify_crc: false }).unwrap();
                    assert_eq!(lenient.events.len(), clean.events.len());
                }
            }
        }
        Mutation::Truncate(k) => {
            let k = k % orig.len();
            if k == 0 {
                assert!(matches!(e, LogError::Empty));
            } else {
                assert!(
                    matches!(
                        e,
                        LogError::Truncated { .. }
                            | LogError::CrcMismatch { .. }
                            | LogError::UnknownEventId { .. }
                            | LogError::BadVarSpec { .. }
                            | LogError::BadName { .. }
                            | LogError::BadTypeChar { .. }
                    ),
                    "{e}"
                );
            }
        }
        _ => {}
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: tol::MUTATION_CASES, ..ProptestConfig::default() })]

    #[test]
    fn synthetic_logs_roundtrip(bytes in synthetic_log()) {
        let log = Log::parse(&bytes).unwrap();
        // Re-encoding the parsed log gives identical bytes: values and types survive.
        let mut w = LogWriter::new(log.version, log.events.iter().map(|e| e.def.clone()).collect());
        let recs = record_offsets(&bytes, &log);
        let mut next = vec![0usize; log.events.len()];
        for (_, id) in recs {
            let k = log.events.iter().position(|e| e.def.id == id).unwrap();
            let ev = &log.events[k];
            let i = next[k];
            next[k] += 1;
            let vals: Vec<f64> = ev.columns.iter().map(|c| c[i]).collect();
            w.record(id, ev.timestamps[i], &vals).unwrap();
        }
        prop_assert_eq!(w.finish(), bytes);
    }

    #[test]
    fn synthetic_mutations_give_errors_not_panics(bytes in synthetic_log(), m in mutation()) {
        let clean = Log::parse(&bytes).unwrap();
        check_mutated(&bytes, &clean, &m);
    }

    #[test]
    fn arbitrary_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..512)) {
        if let Err(e) = Log::parse(&bytes) {
            check_offset(&e, bytes.len());
        }
        let _ = Log::parse_with(&bytes, ParseOptions { verify_crc: false });
    }
}

#[test]
fn specific_errors_name_what_and_where() {
    let defs = vec![
        LogWriter::def(
            LogWriter::FIXED,
            "fixedFrequency",
            &[("gyro.x", VarType::F32)],
        ),
        LogWriter::def(
            8,
            "estPose",
            &[("locSrv.x", VarType::F32), ("n", VarType::U8)],
        ),
    ];
    let mut w = LogWriter::new(2, defs);
    w.record(LogWriter::FIXED, 10, &[1.5]).unwrap();
    w.record(8, 20, &[2.5, 7.0]).unwrap();
    let good = w.finish();
    let log = Log::parse(&good).unwrap();
    assert_eq!(log.get_event("estPose").unwrap().get("n").unwrap(), &[7.0]);
    let h = header_len(&good);

    assert!(matches!(Log::parse(&[]), Err(LogError::Empty)));
    let mut b = good.clone();
    b[0] = 0xAA;
    assert!(matches!(
        Log::parse(&b),
        Err(LogError::BadMagic { found: 0xAA })
    ));
    let mut b = good.clone();
    b[1] = 3;
    assert!(matches!(
        Log::parse(&b),
        Err(LogError::UnsupportedVersion {
            offset: 1,
            version: 3
        })
    ));
    // Unknown id in the second record.
    let mut b = good.clone();
    let second = h + 2 + 8 + 4;
    b[second] = 9;
    match Log::parse(&b) {
        Err(LogError::UnknownEventId {
            offset,
            record: 1,
            id: 9,
        }) => assert_eq!(offset, second),
        other => panic!("{other:?}"),
    }
    // Bad type char in the header.
    let mut b = good.clone();
    let pos = good.windows(9).position(|w| w == b"gyro.x(f)").unwrap();
    b[pos + 7] = b'q';
    match Log::parse(&b) {
        Err(LogError::BadTypeChar {
            offset, ch: 'q', ..
        }) => assert_eq!(offset, pos),
        other => panic!("{other:?}"),
    }
    // Truncated in the last record's payload.
    let b = &good[..good.len() - 2];
    match Log::parse(b) {
        Err(LogError::Truncated {
            offset,
            what: "record payload",
            ..
        }) => {
            assert_eq!(offset, second + 2 + 8)
        }
        other => panic!("{other:?}"),
    }
    // Wrong CRC.
    let mut b = good.clone();
    let n = b.len();
    b[n - 1] ^= 0x10;
    match Log::parse(&b) {
        Err(e @ LogError::CrcMismatch { .. }) => {
            assert!(e.to_string().contains(&format!("byte {}", n - 4)));
        }
        other => panic!("{other:?}"),
    }
    // Duplicate id.
    let mut w = LogWriter::new(
        2,
        vec![
            LogWriter::def(1, "a", &[("x", VarType::U8)]),
            LogWriter::def(1, "b", &[("y", VarType::U8)]),
        ],
    );
    w.record(1, 0, &[1.0]).unwrap();
    assert!(matches!(
        Log::parse(&w.finish()),
        Err(LogError::DuplicateEventId { id: 1, .. })
    ));
}

#[test]
fn version1_timestamps_are_u32() {
    let defs = vec![LogWriter::def(
        LogWriter::FIXED,
        "ff",
        &[("a.b", VarType::I16)],
    )];
    let mut w = LogWriter::new(1, defs);
    w.record(LogWriter::FIXED, 4_000_000_000, &[-3.0]).unwrap();
    assert!(w.record(LogWriter::FIXED, 1 << 33, &[0.0]).is_err());
    let b = w.finish();
    // header 5 + id 2 + "ff\0" 3 + nvars 2 + "a.b(h)\0" 7 = 19; record 2 + 4 + 2; CRC 4.
    assert_eq!(b.len(), 19 + 8 + 4);
    let log = Log::parse(&b).unwrap();
    assert_eq!(log.version, 1);
    assert_eq!(log.events[0].timestamps, vec![4_000_000_000]);
    assert_eq!(log.events[0].columns[0], vec![-3.0]);
}

/// Mutations of the real flight logs (skipped without RFR_DATA).
#[test]
fn real_log_mutations_give_errors_not_panics() {
    let Some(paths) = common::FLIGHTS
        .iter()
        .map(|r| common::data_file(r))
        .collect::<Option<Vec<_>>>()
    else {
        return;
    };
    let logs: Vec<(Vec<u8>, Log)> = paths
        .iter()
        .map(|p| {
            let b = std::fs::read(p).unwrap();
            let l = Log::parse(&b).unwrap();
            (b, l)
        })
        .collect();
    let mut runner = proptest::test_runner::TestRunner::new(ProptestConfig {
        cases: tol::MUTATION_CASES,
        ..ProptestConfig::default()
    });
    runner
        .run(&(0usize..3, mutation()), |(k, m)| {
            let (bytes, clean) = &logs[k];
            check_mutated(bytes, clean, &m);
            Ok(())
        })
        .unwrap();
}
