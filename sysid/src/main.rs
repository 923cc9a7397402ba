//! `sysid fit <data> [--params FILE] [--report FILE]` and
//! `sysid validate <data> [--report FILE] [--figure FILE]`; `<data>` is the shared data folder (RFR_DATA).

use std::path::PathBuf;
use std::process::ExitCode;
use sysid::report;

fn opt(args: &[String], name: &str, default: &str) -> PathBuf {
    args.windows(2)
        .find(|w| w[0] == name)
        .map_or_else(|| PathBuf::from(default), |w| PathBuf::from(&w[1]))
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (Some(cmd), Some(data)) = (args.first(), args.get(1)) else {
        eprintln!("usage: sysid fit <data-dir> [--params FILE] [--report FILE]\n       sysid validate <data-dir> [--report FILE] [--figure FILE]");
        return ExitCode::from(2);
    };
    let data = PathBuf::from(data);
    let result = (|| -> Result<(), sysid::SysidError> {
        let id = report::identify(&data)?;
        match cmd.as_str() {
            "fit" => {
                let p = opt(
                    &args,
                    "--params",
                    "sysid/params/cf21-logging-identified.toml",
                );
                let r = opt(&args, "--report", "docs/sysid.md");
                report::write_file(&p, &report::params_toml(&id)?)?;
                report::write_file(&r, &report::identification_markdown(&id))?;
                println!("wrote {} and {}", p.display(), r.display());
            }
            "validate" => {
                let r = opt(&args, "--report", "docs/validation.md");
                let fig = opt(&args, "--figure", "docs/validation-kstep.svg");
                let v = report::validate(&id)?;
                // The repository's page also gets the selection-bias check (three
                // times the validation's run time, so not part of `rfr validate`).
                let sel = report::selection::trim_selection(&id)?;
                let md = report::validation_markdown(&id, &v)
                    + "\n"
                    + &report::selection::trim_selection_markdown(&sel);
                report::write_file(&r, &md)?;
                report::write_file(&fig, &report::validation_svg(&v))?;
                println!("wrote {} and {}", r.display(), fig.display());
            }
            other => {
                return Err(sysid::SysidError::Data(format!(
                    "unknown command {other:?}"
                )))
            }
        }
        Ok(())
    })();
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
