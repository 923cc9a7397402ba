//! Finding flights in any folder: nested folders, logs without the needed events, a
//! damaged log (read up to its damage, or refused in strict mode), files that are not logs.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;
use std::path::PathBuf;
use sysid::report::discover_flights_with;

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rfr-sysid-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn a_folder_of_logs_is_found_recursively_with_notes_for_what_is_skipped() {
    let Some(data) = common::data_dir() else {
        return;
    };
    let flights = data.join("crazyflie/flights");
    let d = scratch("discover");
    let (a, b) = (d.join("lab/day1"), d.join("lab/day2/cf7"));
    for dir in [&a, &b, &d.join("flow")] {
        std::fs::create_dir_all(dir).unwrap();
        std::fs::copy(flights.join("config.txt"), dir.join("config.txt")).unwrap();
    }
    std::fs::copy(flights.join("jana00"), a.join("log00")).unwrap();
    // jana10 cut at 90 %: read up to the cut with a warning.
    let bytes = std::fs::read(flights.join("jana10")).unwrap();
    std::fs::write(b.join("log03"), &bytes[..bytes.len() * 9 / 10]).unwrap();
    // A flow-deck log (no rpm, no motion capture): skipped with a note.
    std::fs::copy(data.join("crazyflie/mekf/fr00"), d.join("flow/fr00")).unwrap();
    // Not logs: a CSV beside a config, and a log without a config.txt beside it.
    std::fs::write(a.join("notes.csv"), "a,b\n1,2\n").unwrap();
    std::fs::copy(flights.join("jana00"), d.join("lab/stray")).unwrap();

    let found = discover_flights_with(&d, false).unwrap();
    let names: Vec<&str> = found.flights.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(names, ["log00", "log03"]);
    assert_eq!(found.skipped.len(), 1, "{:?}", found.skipped);
    assert!(found.skipped[0].0.ends_with("flow/fr00"));
    assert_eq!(found.warnings.len(), 1, "{:?}", found.warnings);
    assert!(found.warnings[0].0.ends_with("log03"));
    assert!(found.warnings[0].1.contains("damaged at byte"));
    // The cut flight keeps ≈ 90 % of its samples.
    let full = sysid::flight::Flight::load(&flights.join("jana10")).unwrap();
    let cut = &found.flights[1];
    assert!(cut.len() * 10 >= full.len() * 8 && cut.len() < full.len());
    // Strict mode refuses the damaged log.
    assert!(discover_flights_with(&d, true).is_err());
    let _ = std::fs::remove_dir_all(&d);
}
