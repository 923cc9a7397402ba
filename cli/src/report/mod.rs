//! Flight outputs: `flight.csv` (SI units, one row per controller tick) and a
//! self-contained `report.html` (inline SVG plots, no scripts, no network).
//!
//! [`plot`] is the plot engine, [`html`] the report writer; [`flight`], [`sweep`] and
//! [`replay`] hold each subcommand's CSV and plots.

pub mod flight;
pub mod html;
pub mod plot;
pub mod replay;
pub mod sweep;

pub use flight::{flight_plots, reference_plots, write_csv};
pub use html::{esc, write_html};
pub use plot::{to_png, to_svg, write_pngs, Plot, Series, Spec};
pub use replay::{replay_plots, write_replay_csv};
pub use sweep::sweep_plots;
