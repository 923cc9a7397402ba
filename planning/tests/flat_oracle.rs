//! The library's one flatness construction (`vehicle::flat`, through `planning::flat_state`
//! and the controller's `vehicle::flat_attitude`) against an independent textbook map kept
//! here only as an oracle: unit-vector derivatives by projection matrices, the full
//! `R`, `Ṙ`, `R̈`, and ω, ω̇ from the skew parts of `RᵀṘ` and `RᵀR̈` (`ω̂²` is symmetric).
//! Synthetic pieces only, so it runs without flight data.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::test_pieces as pieces;
use common::tolerances::*;
use linalg::{Matrix3, Vector3};
use planning::{flat_state, FlatOutput, Vehicle};
use vehicle::XMixer;

/// Attitude and rates of the textbook map.
struct Oracle {
    r: Matrix3<f64>,
    thrust_acc: f64,
    omega: Vector3<f64>,
    omega_dot: Vector3<f64>,
}

/// `P(e) = I − e eᵀ`, the projection onto the plane normal to `e`.
fn proj(e: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::from_fn(|i, k| if i == k { 1.0 } else { 0.0 } - e[i] * e[k])
}

/// `(e, ė, ë)` of `e = u/‖u‖`: `ė = P u̇/n` and, differentiating that product,
/// `ë = (Ṗ u̇ + P ü)/n − P u̇ ṅ/n²` with `Ṗ = −(ė eᵀ + e ėᵀ)` and `ṅ = e·u̇`.
fn unit(u: [Vector3<f64>; 3]) -> [Vector3<f64>; 3] {
    let n = u[0].norm();
    let e = u[0] * (1.0 / n);
    let p = proj(&e);
    let de = p * u[1] * (1.0 / n);
    let dp = Matrix3::from_fn(|i, k| -(de[i] * e[k] + e[i] * de[k]));
    let dn = e.dot(&u[1]);
    let dde = (dp * u[1] + p * u[2]) * (1.0 / n) - p * u[1] * (dn / (n * n));
    [e, de, dde]
}

/// `(a × b)` and its first two derivatives, from those of `a` and `b`.
fn cross(a: &[Vector3<f64>; 3], b: &[Vector3<f64>; 3]) -> [Vector3<f64>; 3] {
    [
        a[0].cross(&b[0]),
        a[1].cross(&b[0]) + a[0].cross(&b[1]),
        a[2].cross(&b[0]) + a[1].cross(&b[1]) * 2.0 + a[0].cross(&b[2]),
    ]
}

fn columns(x: &Vector3<f64>, y: &Vector3<f64>, z: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::from_fn(|i, k| [x, y, z][k][i])
}

/// `vee((M − Mᵀ)/2)`.
fn vee_skew(m: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(
        0.5 * (m[(2, 1)] - m[(1, 2)]),
        0.5 * (m[(0, 2)] - m[(2, 0)]),
        0.5 * (m[(1, 0)] - m[(0, 1)]),
    )
}

fn oracle(out: &FlatOutput<f64>, g: f64) -> Oracle {
    let t = out.acc + Vector3::new(0.0, 0.0, g);
    let z = unit([t, out.jerk, out.snap]);
    let (psi, w1, w2) = (out.yaw, out.yaw_rate, out.yaw_acc);
    let xc = [
        Vector3::new(psi.cos(), psi.sin(), 0.0),
        Vector3::new(-psi.sin(), psi.cos(), 0.0) * w1,
        Vector3::new(-psi.sin(), psi.cos(), 0.0) * w2
            - Vector3::new(psi.cos(), psi.sin(), 0.0) * (w1 * w1),
    ];
    let y = unit(cross(&z, &xc));
    let x = cross(&y, &z);
    let r = columns(&x[0], &y[0], &z[0]);
    let dr = columns(&x[1], &y[1], &z[1]);
    let ddr = columns(&x[2], &y[2], &z[2]);
    Oracle {
        r,
        thrust_acc: t.norm(),
        omega: vee_skew(&(r.transpose() * dr)),
        omega_dot: vee_skew(&(r.transpose() * ddr)),
    }
}

fn rel(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    (*a - *b).amax() / (1.0 + b.amax())
}

/// Worst relative differences (R, thrust acceleration, ω, ω̇) of one map against the oracle.
#[derive(Default)]
struct Worst([f64; 4]);

impl Worst {
    fn add(&mut self, o: &Oracle, r: &Matrix3<f64>, f: f64, w: &Vector3<f64>, dw: &Vector3<f64>) {
        let e = [
            (*r - o.r).amax(),
            (f - o.thrust_acc).abs() / (1.0 + o.thrust_acc),
            rel(w, &o.omega),
            rel(dw, &o.omega_dot),
        ];
        for (m, e) in self.0.iter_mut().zip(e) {
            *m = m.max(e);
        }
    }
}

#[test]
fn both_library_maps_agree_with_the_textbook_oracle() {
    let v = Vehicle::<f64>::crazyflie21_logging();
    let g = v.gravity();
    let mixer = XMixer::<f64>::crazyflie21();
    let (mut planning_worst, mut vehicle_worst) = (Worst::default(), Worst::default());
    let mut checked = 0;
    for p in pieces() {
        for k in 0..40 {
            let out = p.eval(k as f64 * 0.025);
            let s = flat_state(&v, &out);
            if s.flags.degenerate() {
                continue;
            }
            let o = oracle(&out, g);
            planning_worst.add(&o, &s.rotation, s.thrust_acc(&v), &s.omega, &s.omega_dot);
            // the inputs: Euler's equation on the oracle's rates, and the forward mixer
            // gives back thrust and torque from the motor forces
            let jm = v.inertia();
            let torque = jm * o.omega_dot + o.omega.cross(&(jm * o.omega));
            // (relative to the inertia times the rates' scale: τ itself is O(1e-5) N·m)
            let scale = jm.amax() * (1.0 + o.omega_dot.amax() + o.omega.amax().powi(2));
            let err = (s.torque - torque).amax() / scale;
            assert!(err < FLAT_VS_ORACLE_F64, "torque {err:e}");
            let (thrust, tau) = mixer.wrench(&s.motor_forces);
            assert!((thrust - s.thrust).abs() < FLAT_IDENTITY_F64);
            assert!((tau - s.torque).amax() < FLAT_IDENTITY_F64);

            let (a, j, sn) = (&out.acc, &out.jerk, Some(&out.snap));
            let c = vehicle::flat_attitude(a, j, sn, out.yaw, out.yaw_rate, out.yaw_acc, g)
                .expect("the controller's map refused a regular sample");
            let (r, f) = (&c.rotation, c.thrust_acc);
            vehicle_worst.add(&o, r, f, &c.angular_velocity, &c.angular_acceleration);
            // jerk-only feed-forward: the same ω, no ω̇
            let c0 =
                vehicle::flat_attitude(a, j, None, out.yaw, out.yaw_rate, out.yaw_acc, g).unwrap();
            assert_eq!(c0.angular_velocity, c.angular_velocity);
            assert_eq!(c0.angular_acceleration, Vector3::zeros());
            checked += 1;
        }
    }
    assert!(checked > 100, "only {checked} regular samples");
    for (name, w) in [("planning", &planning_worst), ("vehicle", &vehicle_worst)] {
        eprintln!("{name} vs oracle: R, f, ω, ω̇ = {:?}", w.0);
        assert!(
            w.0.iter().all(|e| *e < FLAT_VS_ORACLE_F64),
            "{name}: {:?}",
            w.0
        );
    }
}
