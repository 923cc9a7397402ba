//! The harness: a table of named cases, run in order, one line per result and a closing
//! line `N passed, N failed`.
//!
//! Output goes to any [`core::fmt::Write`] (semihosting stdout on the target, a `String`
//! on the host). No allocation: golden outputs are compared value by value as the case
//! produces them.

use crate::golden::GOLDEN;
use crate::tolerances::Tolerance;
use core::fmt::Write;

/// What a self-checking case returns: `Err` carries a one-line reason.
pub type CaseResult = Result<(), &'static str>;

/// A self-checking case: the case decides pass/fail on the target itself.
#[derive(Debug, Clone, Copy)]
pub struct Case {
    /// `<module>::<case>`, unique over all modules.
    pub name: &'static str,
    /// The test body.
    pub run: fn() -> CaseResult,
}

/// Receives a golden case's f32 outputs, in order.
pub trait Sink {
    /// One output value.
    fn push(&mut self, x: f32);
    /// Several output values.
    fn extend(&mut self, xs: &[f32]) {
        for &x in xs {
            self.push(x);
        }
    }
}

/// A golden case: its outputs must match the host's f32 results stored in
/// [`crate::golden::GOLDEN`] under the same name, within `tolerance`.
#[derive(Debug, Clone, Copy)]
pub struct Vector {
    /// `<module>::<case>`, unique over all modules.
    pub name: &'static str,
    /// Produces the outputs (pure function of fixed inputs).
    pub compute: fn(&mut dyn Sink),
    /// Allowed distance from the host's result.
    pub tolerance: Tolerance,
    /// What the golden file keeps of the host's result.
    pub record: Record,
}

/// What the golden file keeps of a case's outputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Record {
    /// Every value.
    Full,
    /// The [`digest`] of every value's bit pattern, the count, and every `every`-th row
    /// of `row` values (rows 0, `every`, 2·`every`, …) for a readable first difference.
    /// Bit-exact cases only: the digest admits no ULP.
    Digest {
        /// Values per row.
        row: usize,
        /// Row stride of the kept sample.
        every: usize,
    },
}

impl Record {
    /// Index in the kept sample of output `n`, `None` when the sample leaves it out.
    pub fn sample_index(self, n: usize) -> Option<usize> {
        match self {
            Record::Full => Some(n),
            Record::Digest { row, every } => {
                let r = n / row;
                (r % every == 0).then_some((r / every) * row + n % row)
            }
        }
    }
}

/// 64-bit FNV-1a offset basis.
pub const DIGEST_INIT: u64 = 0xcbf2_9ce4_8422_2325;

/// FNV-1a (64 bit) of the four little-endian bytes of `bits`, continuing from `h`: every
/// single-bit change of an input changes the result (each byte step is a bijection of
/// the state), so one flipped bit anywhere in a recording fails the comparison.
pub fn digest(mut h: u64, bits: u32) -> u64 {
    for b in bits.to_le_bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// The host's record of one golden case (the table in [`crate::golden`]).
#[derive(Debug, Clone, Copy)]
pub struct Golden {
    /// The case's name.
    pub name: &'static str,
    /// How many values the case produces.
    pub len: usize,
    /// [`digest`] of all of them, for a [`Record::Digest`] case.
    pub digest: Option<u64>,
    /// Bit patterns of every value, or of the kept rows of a [`Record::Digest`] case.
    pub values: &'static [u32],
}

/// Counts of one run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Summary {
    /// Cases that passed.
    pub passed: u32,
    /// Cases that failed.
    pub failed: u32,
}

/// Distance in units in the last place between two f32 bit patterns (ordered so that
/// −0 and +0 are 0 apart); `None` when either is NaN and the patterns differ.
pub fn ulp_distance(a: u32, b: u32) -> Option<u32> {
    if a == b {
        return Some(0);
    }
    if f32::from_bits(a).is_nan() || f32::from_bits(b).is_nan() {
        return None;
    }
    let key = |x: u32| -> i64 {
        if x & 0x8000_0000 != 0 {
            -i64::from(x & 0x7fff_ffff)
        } else {
            i64::from(x)
        }
    };
    u32::try_from((key(a) - key(b)).unsigned_abs()).ok()
}

/// Compares pushed values with an expected bit-pattern list (all values, or the sample
/// of a [`Record::Digest`] case) and hashes them.
struct Compare<'a> {
    expected: &'a [u32],
    record: Record,
    digest: u64,
    n: usize,
    max_ulp: u32,
    /// First value beyond the tolerance: (index, got, expected).
    first_bad: Option<(usize, u32, u32)>,
    limit: u32,
}

impl Sink for Compare<'_> {
    fn push(&mut self, x: f32) {
        let got = x.to_bits();
        self.digest = digest(self.digest, got);
        let Some(k) = self.record.sample_index(self.n) else {
            self.n += 1;
            return;
        };
        match self.expected.get(k) {
            Some(&want) => {
                let d = ulp_distance(got, want);
                match d {
                    Some(d) if d <= self.limit => self.max_ulp = self.max_ulp.max(d),
                    _ => {
                        self.max_ulp = self.max_ulp.max(d.unwrap_or(u32::MAX));
                        if self.first_bad.is_none() {
                            self.first_bad = Some((self.n, got, want));
                        }
                    }
                }
            }
            None => {
                if self.first_bad.is_none() {
                    self.first_bad = Some((self.n, got, 0));
                }
            }
        }
        self.n += 1;
    }
}

/// Looks up the host's results for a golden case.
pub fn golden(name: &str) -> Option<&'static Golden> {
    GOLDEN.iter().find(|g| g.name == name)
}

/// Runs one golden case against the host's results; prints one line.
pub fn run_vector(v: &Vector, out: &mut dyn Write) -> bool {
    let Some(g) = golden(v.name) else {
        let _ = writeln!(out, "FAIL {}: no golden entry (bless on the host)", v.name);
        return false;
    };
    let mut c = Compare {
        expected: g.values,
        record: v.record,
        digest: DIGEST_INIT,
        n: 0,
        max_ulp: 0,
        first_bad: None,
        limit: v.tolerance.max_ulp,
    };
    (v.compute)(&mut c);
    let digest_ok = g.digest.is_none_or(|d| d == c.digest);
    let ok = c.first_bad.is_none() && c.n == g.len && digest_ok;
    if ok {
        let _ = writeln!(
            out,
            "ok   {} ({} values, max {} ulp, limit {})",
            v.name, c.n, c.max_ulp, v.tolerance.max_ulp
        );
    } else if let Some((i, got, want)) = c.first_bad {
        let _ = writeln!(
            out,
            "FAIL {}: value {} is {:#010x} ({:e}), host {:#010x} ({:e}); max {} ulp, limit {}",
            v.name,
            i,
            got,
            f32::from_bits(got),
            want,
            f32::from_bits(want),
            c.max_ulp,
            v.tolerance.max_ulp
        );
    } else if c.n != g.len {
        let _ = writeln!(
            out,
            "FAIL {}: produced {} values, host {}",
            v.name, c.n, g.len
        );
    } else {
        let _ = writeln!(
            out,
            "FAIL {}: digest {:#018x}, host {:#018x} (every kept row matches: the \
             difference is in a row the golden file leaves out)",
            v.name,
            c.digest,
            g.digest.unwrap_or(0)
        );
    }
    ok
}

/// Runs one self-checking case; prints one line.
pub fn run_case(c: &Case, out: &mut dyn Write) -> bool {
    match (c.run)() {
        Ok(()) => {
            let _ = writeln!(out, "ok   {}", c.name);
            true
        }
        Err(why) => {
            let _ = writeln!(out, "FAIL {}: {}", c.name, why);
            false
        }
    }
}

/// Runs every registered case ([`crate::cases::CASES`], then [`crate::cases::VECTORS`])
/// and prints the closing line `N passed, N failed`.
pub fn run_all(out: &mut dyn Write) -> Summary {
    let mut s = Summary::default();
    let mut count = |ok: bool| {
        if ok {
            s.passed += 1;
        } else {
            s.failed += 1;
        }
    };
    for group in crate::cases::CASES {
        for c in *group {
            count(run_case(c, out));
        }
    }
    for group in crate::cases::VECTORS {
        for v in *group {
            count(run_vector(v, out));
        }
    }
    let _ = writeln!(out, "{} passed, {} failed", s.passed, s.failed);
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ulp_distance_orders_across_zero() {
        assert_eq!(ulp_distance(0x8000_0000, 0), Some(0)); // −0 vs +0
        assert_eq!(
            ulp_distance(1.0f32.to_bits(), 1.0f32.next_up().to_bits()),
            Some(1)
        );
        assert_eq!(
            ulp_distance(f32::MIN_POSITIVE.to_bits(), (-f32::MIN_POSITIVE).to_bits()),
            Some(2 * f32::MIN_POSITIVE.to_bits())
        );
        assert_eq!(ulp_distance(f32::NAN.to_bits(), 1.0f32.to_bits()), None);
    }

    fn three(s: &mut dyn Sink) {
        s.extend(&[1.0, 2.0, 3.0]);
    }

    #[test]
    fn compare_detects_value_and_length_mismatch() {
        let tol = Tolerance {
            max_ulp: 0,
            reason: "test",
        };
        let check = |expected: &[u32], limit: u32| {
            let mut c = Compare {
                expected,
                record: Record::Full,
                digest: DIGEST_INIT,
                n: 0,
                max_ulp: 0,
                first_bad: None,
                limit,
            };
            three(&mut c);
            c.first_bad.is_none() && c.n == expected.len()
        };
        let exact = [1.0f32.to_bits(), 2.0f32.to_bits(), 3.0f32.to_bits()];
        assert!(check(&exact, tol.max_ulp));
        let off = [
            1.0f32.to_bits(),
            2.0f32.next_up().to_bits(),
            3.0f32.to_bits(),
        ];
        assert!(!check(&off, 0));
        assert!(check(&off, 1));
        assert!(!check(&exact[..2], 0));
        let longer = [exact[0], exact[1], exact[2], exact[0]];
        assert!(!check(&longer, 0));
    }

    /// 12 rows of 5 values: a smooth recording like the figure-8's.
    fn rows(s: &mut dyn Sink) {
        for r in 0..12u16 {
            for j in 0..5u16 {
                s.push(f32::from(r) * 0.25 + f32::from(j));
            }
        }
    }

    fn outputs(f: fn(&mut dyn Sink)) -> std::vec::Vec<u32> {
        struct V(std::vec::Vec<u32>);
        impl Sink for V {
            fn push(&mut self, x: f32) {
                self.0.push(x.to_bits());
            }
        }
        let mut v = V(std::vec::Vec::new());
        f(&mut v);
        v.0
    }

    /// Compares `produced` with a digest record of `host` (rows of 5, every 4th kept).
    fn digest_check(host: &[u32], produced: &[u32]) -> bool {
        let record = Record::Digest { row: 5, every: 4 };
        let kept: std::vec::Vec<u32> = (0..host.len())
            .filter(|&n| record.sample_index(n).is_some())
            .map(|n| host[n])
            .collect();
        let d = host.iter().fold(DIGEST_INIT, |h, &b| digest(h, b));
        let mut c = Compare {
            expected: &kept,
            record,
            digest: DIGEST_INIT,
            n: 0,
            max_ulp: 0,
            first_bad: None,
            limit: 0,
        };
        for &b in produced {
            c.push(f32::from_bits(b));
        }
        c.first_bad.is_none() && c.n == host.len() && c.digest == d
    }

    #[test]
    fn digest_record_keeps_every_nth_row() {
        let r = Record::Digest { row: 5, every: 4 };
        let kept: std::vec::Vec<usize> = (0..60).filter_map(|n| r.sample_index(n)).collect();
        assert_eq!(kept, (0..15).collect::<std::vec::Vec<_>>());
        assert_eq!(r.sample_index(20), Some(5)); // row 4, first value
        assert_eq!(r.sample_index(7), None); // row 1
    }

    #[test]
    fn digest_catches_every_single_bit_flip_outside_the_sample() {
        let host = outputs(rows);
        assert!(digest_check(&host, &host));
        let record = Record::Digest { row: 5, every: 4 };
        let mut unsampled = 0;
        for n in 0..host.len() {
            for bit in 0..32 {
                let mut p = host.clone();
                p[n] ^= 1 << bit;
                assert!(
                    !digest_check(&host, &p),
                    "flip of bit {bit} of value {n} passed"
                );
            }
            unsampled += usize::from(record.sample_index(n).is_none());
        }
        assert_eq!(unsampled, 45); // most flips are seen only by the digest
                                   // A value dropped or added fails too.
        assert!(!digest_check(&host, &host[..host.len() - 1]));
        let mut longer = host.clone();
        longer.push(host[0]);
        assert!(!digest_check(&host, &longer));
    }
}
