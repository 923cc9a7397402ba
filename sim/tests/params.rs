//! Parameter sets: validation, TOML round trip, committed files, typed errors.
#![allow(clippy::unwrap_used, clippy::expect_used)] // a panic is a test failure

use sim::{LoadError, ParamError, Quadrotor, QuadrotorParams};
use std::path::Path;

fn dir() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("params")
}

#[test]
fn presets_are_valid_and_differ_only_in_mass() {
    let s = QuadrotorParams::crazyflie21_stock();
    let l = QuadrotorParams::crazyflie21_logging();
    s.validate().unwrap();
    l.validate().unwrap();
    assert_eq!(s.airframe.mass, 0.027);
    assert_eq!(l.airframe.mass, 0.0347);
    assert_eq!(
        QuadrotorParams {
            airframe: vehicle::Airframe {
                mass: 0.027,
                ..l.airframe
            },
            ..l.clone()
        },
        s
    );
    assert_eq!(l.airframe.inertia[2][2], 29.261652e-6);
    let expect = (0.12f64 / 2.2e-10).sqrt();
    assert!((l.max_rpm() - expect).abs() <= sim::tolerances::ALGEBRA_REL * expect);
}

#[test]
fn toml_round_trip() {
    let mut p = QuadrotorParams::crazyflie21_logging();
    p.linear_drag = [0.01, 0.02, 0.03];
    p.velocity_moment = [[1e-4, -2e-4], [3e-4, 0.0], [0.0, 5e-6]];
    p.torque_offset = [1e-6, -1e-6, 2e-7];
    p.motor_time_constant = 0.025;
    let text = p.to_toml_string().unwrap();
    let q = QuadrotorParams::from_toml_str(&text).unwrap();
    assert_eq!(p, q);
    // Through a file too.
    let path = std::env::temp_dir().join(format!("sim-params-{}.toml", std::process::id()));
    p.save(&path).unwrap();
    assert_eq!(QuadrotorParams::load(&path).unwrap(), p);
    let _ = std::fs::remove_file(&path);
}

#[test]
fn committed_parameter_files_match_the_presets() {
    for (file, preset) in [
        (
            "crazyflie21_stock.toml",
            QuadrotorParams::crazyflie21_stock(),
        ),
        (
            "crazyflie21_logging.toml",
            QuadrotorParams::crazyflie21_logging(),
        ),
    ] {
        let p = QuadrotorParams::load(&dir().join(file)).unwrap();
        assert_eq!(p, preset, "{file}");
    }
}

#[test]
fn bad_files_give_typed_errors() {
    let good = QuadrotorParams::crazyflie21_logging()
        .to_toml_string()
        .unwrap();
    // Invalid values.
    let neg = good.replace("mass = 0.0347", "mass = -0.0347");
    assert!(matches!(
        QuadrotorParams::from_toml_str(&neg),
        Err(LoadError::Invalid(ParamError::NotPositive {
            field: "mass"
        }))
    ));
    let tau = good.replace("motor_time_constant = 0.0", "motor_time_constant = -1.0");
    assert!(matches!(
        QuadrotorParams::from_toml_str(&tau),
        Err(LoadError::Invalid(ParamError::Negative {
            field: "motor_time_constant"
        }))
    ));
    // Missing and unknown fields, wrong types, garbage.
    let missing: String = good
        .lines()
        .filter(|l| !l.starts_with("gravity"))
        .map(|l| format!("{l}\n"))
        .collect();
    assert!(matches!(
        QuadrotorParams::from_toml_str(&missing),
        Err(LoadError::Toml(_))
    ));
    let unknown = format!("{good}\nwingspan = 3.0\n");
    assert!(matches!(
        QuadrotorParams::from_toml_str(&unknown),
        Err(LoadError::Toml(_))
    ));
    let wrong = good.replace("mass = 0.0347", "mass = \"heavy\"");
    assert!(matches!(
        QuadrotorParams::from_toml_str(&wrong),
        Err(LoadError::Toml(_))
    ));
    assert!(matches!(
        QuadrotorParams::from_toml_str("\u{0}\u{1}[["),
        Err(LoadError::Toml(_))
    ));
    assert!(matches!(
        QuadrotorParams::load(Path::new("/nonexistent/x.toml")),
        Err(LoadError::Io(_))
    ));
    // The error message names the field.
    let msg = QuadrotorParams::from_toml_str(&neg)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("mass"), "{msg}");
}

#[test]
fn inertia_validation() {
    let mut p = QuadrotorParams::crazyflie21_logging();
    p.airframe.inertia[0][1] = 1e-6;
    assert_eq!(p.validate(), Err(ParamError::InertiaNotSymmetric));
    p.airframe.inertia[1][0] = 1e-6;
    p.validate().unwrap();
    p.airframe.inertia = [[1e-5, 2e-5, 0.0], [2e-5, 1e-5, 0.0], [0.0, 0.0, 1e-5]];
    assert_eq!(p.validate(), Err(ParamError::InertiaNotPositiveDefinite));
    p.airframe.inertia[2][2] = f64::NAN;
    assert_eq!(
        p.validate(),
        Err(ParamError::NonFinite { field: "inertia" })
    );
    assert!(Quadrotor::<f64>::new(&p).is_err());
}

#[test]
fn products_of_inertia_are_honoured() {
    // A full inertia: the cached inverse must invert it.
    let mut p = QuadrotorParams::crazyflie21_logging();
    p.airframe.inertia = [
        [16e-6, 1e-6, -0.5e-6],
        [1e-6, 17e-6, 0.3e-6],
        [-0.5e-6, 0.3e-6, 29e-6],
    ];
    p.airframe.gravity = 0.0;
    let quad = Quadrotor::<f64>::new(&p).unwrap();
    let mut x = quad.hover_state(linalg::Vector3::zeros());
    x.omega = linalg::Vector3::new(1.0, -2.0, 3.0);
    let off = sim::MotorInput::Rpm([0.0; 4]);
    let l0 = quad.angular_momentum_world(&x);
    let y = sim::simulate(&quad, &x, &off, 1e-3, 5000, sim::Integrator::Rk4).unwrap();
    let l1 = quad.angular_momentum_world(&y);
    assert!((l1 - l0).amax() / l0.norm() < sim::tolerances::MOMENTUM_VECTOR_REL_RK4);
}
