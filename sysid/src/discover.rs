//! Finding flight logs in a folder: every uSD log below it (recursively) that has the
//! deck's `config.txt` beside it, prepared for identification; logs without the events
//! identification needs are skipped with their reason.

use crate::flight::Flight;
use crate::SysidError;
use std::path::Path;

/// The flights found under a folder, and the logs that were passed over.
#[derive(Debug, Default)]
pub struct Discovered {
    /// Prepared flights, in path order.
    pub flights: Vec<Flight>,
    /// (log, why it was skipped): logs without the events identification needs
    /// (`fixedFrequency` with gyro, accelerometer, rpm and PWM; `estPose`).
    pub skipped: Vec<(std::path::PathBuf, String)>,
    /// (log, warning): damaged logs read up to their first damage (not in strict mode).
    pub warnings: Vec<(std::path::PathBuf, String)>,
}

/// Every uSD log below `dir`, recursively: a file that starts with the format's magic
/// byte and has a `config.txt` beside it (the deck writes both), in path order.
pub fn usd_logs(dir: &Path) -> Result<Vec<std::path::PathBuf>, SysidError> {
    let io = |path: &Path, source| SysidError::Io {
        path: path.to_path_buf(),
        source,
    };
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let mut entries = std::fs::read_dir(&d)
            .map_err(|e| io(&d, e))?
            .map(|e| e.map(|e| e.path()))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| io(&d, e))?;
        entries.sort();
        let has_config = entries
            .iter()
            .any(|p| p.file_name().is_some_and(|n| n == "config.txt"));
        for p in entries {
            if p.is_dir() {
                stack.push(p);
            } else if has_config && is_usd_log(&p) {
                out.push(p);
            }
        }
    }
    out.sort();
    Ok(out)
}

fn is_usd_log(p: &Path) -> bool {
    use std::io::Read as _;
    let mut b = [0u8; 1];
    std::fs::File::open(p)
        .and_then(|mut f| f.read_exact(&mut b))
        .is_ok()
        && b[0] == flightlog::MAGIC
}

/// Loads every flight below `dir` ([`usd_logs`]); a log that lacks what identification
/// needs is skipped with its reason. A damaged log is read up to its first damage with a
/// warning ([`flightlog::Log::parse_partial`]), or, with `strict`, is an error.
pub fn discover_flights_with(dir: &Path, strict: bool) -> Result<Discovered, SysidError> {
    let mut d = Discovered::default();
    for p in usd_logs(dir)? {
        let (log, damage) = if strict {
            let log = flightlog::Log::from_file(&p)
                .map_err(|e| SysidError::Data(format!("{}: {e}", p.display())))?;
            (log, None)
        } else {
            let part = flightlog::Log::from_file_partial(&p)?;
            (part.log, part.damage)
        };
        if let Some(dmg) = damage {
            d.warnings.push((p.clone(), dmg.to_string()));
        }
        let name = p.file_name().map_or_else(
            || "flight".to_string(),
            |s| s.to_string_lossy().into_owned(),
        );
        match Flight::from_log(&name, &log) {
            Ok(f) => d.flights.push(f),
            Err(SysidError::Log(flightlog::LogError::MissingEvent { name, .. })) => {
                d.skipped.push((p, format!("no `{name}` event")));
            }
            Err(SysidError::Log(flightlog::LogError::MissingColumn { event, name })) => {
                d.skipped.push((p, format!("no `{name}` in `{event}`")));
            }
            Err(e) => return Err(e),
        }
    }
    Ok(d)
}

/// [`discover_flights_with`] in strict mode (a damaged log is an error).
pub fn discover_flights(dir: &Path) -> Result<Discovered, SysidError> {
    discover_flights_with(dir, true)
}

/// Loads the flights below `data` ([`discover_flights`]; skipped logs are dropped).
pub fn load_flights(data: &Path) -> Result<Vec<Flight>, SysidError> {
    let d = discover_flights(data)?;
    if d.flights.len() < 2 {
        return Err(SysidError::Data(format!(
            "{}: {} flight log(s) with rpm and motion capture found; leave-one-flight-out needs at least 2",
            data.display(),
            d.flights.len()
        )));
    }
    Ok(d.flights)
}
