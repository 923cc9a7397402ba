//! Physical constants of the Crazyflie 2.1, SI units, each with its source.
//!
//! Sources: the table "Physical parameters" of the project's CRAZYFLIE.md design notes,
//! which collects them from the Bitcraze datasheet, the crazyflie-firmware platform
//! defaults (`platform_defaults_cf2.h`, `power_distribution_quadrotor.c`,
//! `controller_lee.c`), the shared thrust-stand data and Förster 2015 (J. Förster,
//! "System Identification of the Crazyflie 2.0 Nano Quadrocopter", BSc thesis, ETH
//! Zürich, 2015).
//!
//! The constants are `f64`; each user converts them once with `Real::from_f64` (the
//! parameter types of `sim`, `control` and `planning` are built from them).

/// Mass of a stock Crazyflie 2.1 \[kg\] (Bitcraze datasheet: 27 g).
pub const MASS_STOCK: f64 = 0.027;
/// Mass of the configuration that recorded the shared flight logs \[kg\]: 34.7 g with
/// RPM deck, uSD deck and battery (data README).
pub const MASS_LOGGING: f64 = 0.0347;
/// Mass the firmware's Lee controller assumes by default \[kg\] (`ctrlLee.mass`, 29 g).
pub const MASS_FIRMWARE: f64 = 0.029;

/// Principal moments of inertia about the centre of mass, body axes \[kg·m²\].
/// Source: Förster 2015 (measured on a Crazyflie 2.0; the decks' contribution to the
/// logging configuration was not measured — a known approximation).
pub const INERTIA_DIAG: [f64; 3] = [16.571710e-6, 16.655602e-6, 29.261652e-6];

/// [`INERTIA_DIAG`] as a full matrix, rows \[kg·m²\].
pub const INERTIA: [[f64; 3]; 3] = [
    [INERTIA_DIAG[0], 0.0, 0.0],
    [0.0, INERTIA_DIAG[1], 0.0],
    [0.0, 0.0, INERTIA_DIAG[2]],
];

/// Centre → motor distance \[m\]. Source: firmware `ARM_LENGTH` 0.046.
pub const ARM_LENGTH: f64 = 0.046;

/// Per-axis lever arm of the X layout, `ARM_LENGTH/√2` \[m\], rounded once in `f64`.
pub const LEVER: f64 = core::f64::consts::FRAC_1_SQRT_2 * ARM_LENGTH;

/// Yaw torque per unit thrust κ \[m\]: `τz = κ(−f1 + f2 − f3 + f4)`. Source: firmware
/// `THRUST2TORQUE` 0.0069929 (2.1+ propellers; the legacy propellers' 0.005964552 is
/// from Förster 2015).
pub const THRUST2TORQUE: f64 = 0.0069929;

/// Maximum thrust of one motor \[N\], at PWM 65535. Source: firmware `THRUST_MAX`
/// 0.12 N; the thrust stand agrees (≈12.5 g at PWM 64000).
pub const THRUST_MAX: f64 = 0.12;

/// Thrust coefficient `kf` in `f = kf·rpm²` \[N/rpm²\]. Source: fit to the shared
/// thrust-stand CSV (≈2.2e-10, stock 2.1 propellers); hover balance on the shared
/// flights agrees.
pub const THRUST_COEFFICIENT: f64 = 2.2e-10;

/// Gravitational acceleration \[m/s²\]. Source: firmware `GRAVITY_MAGNITUDE` 9.81.
pub const GRAVITY: f64 = 9.81;
