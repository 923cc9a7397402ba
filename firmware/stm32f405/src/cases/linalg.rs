//! On-target cases of `linalg`: products, 9×9 Cholesky solve and inverse, LU inverse,
//! quaternion integration, SO(3) maps, and the FPU `sqrt` / `mul_add` paths.
//!
//! Inputs come from [`crate::rng::Lcg`], so host and target compute the very same
//! problems. Golden cases (`VECTORS`) must equal the host's f32 bits; self-checking cases
//! (`CASES`) check properties that hold on the target alone.

use crate::harness::{Case, CaseResult, Record, Sink, Vector};
use crate::rng::Lcg;
use crate::tolerances::{self, BASIC_OPS, LIBM};
use linalg::decomp::Cholesky;
use linalg::{Matrix, Matrix3, Matrix9, Quaternion, Real, Vector3, Vector9};

/// Self-checking cases.
pub const CASES: &[Case] = &[
    Case {
        name: "linalg::sqrt_ieee",
        run: sqrt_ieee,
    },
    Case {
        name: "linalg::mul_add_fused",
        run: mul_add_fused,
    },
    Case {
        name: "linalg::sym_rank2_sub9_bits",
        run: sym_rank2_sub9_bits,
    },
    Case {
        name: "linalg::cholesky_9x9_residual",
        run: cholesky_9x9_residual,
    },
    Case {
        name: "linalg::spd_inverse_9x9_residual",
        run: spd_inverse_9x9_residual,
    },
    Case {
        name: "linalg::singular_rejected",
        run: singular_rejected,
    },
    Case {
        name: "linalg::quaternion_drift",
        run: quaternion_drift,
    },
];

/// Golden cases, compared with the host's f32 results.
pub const VECTORS: &[Vector] = &[
    Vector {
        name: "linalg::matmul_9x9",
        compute: matmul_9x9,
        tolerance: BASIC_OPS,
        record: Record::Full,
    },
    Vector {
        name: "linalg::products_3x3",
        compute: products_3x3,
        tolerance: BASIC_OPS,
        record: Record::Full,
    },
    Vector {
        name: "linalg::sandwich_9x9",
        compute: sandwich_9x9,
        tolerance: BASIC_OPS,
        record: Record::Full,
    },
    Vector {
        name: "linalg::cholesky_solve_9x9",
        compute: cholesky_solve_9x9,
        tolerance: BASIC_OPS,
        record: Record::Full,
    },
    Vector {
        name: "linalg::spd_inverse_9x9",
        compute: spd_inverse_9x9,
        tolerance: BASIC_OPS,
        record: Record::Full,
    },
    Vector {
        name: "linalg::lu_inverse_9x9",
        compute: lu_inverse_9x9,
        tolerance: BASIC_OPS,
        record: Record::Full,
    },
    Vector {
        name: "linalg::sqrt_wide_range",
        compute: sqrt_wide_range,
        tolerance: BASIC_OPS,
        record: Record::Full,
    },
    Vector {
        name: "linalg::mul_add_random",
        compute: mul_add_random,
        tolerance: BASIC_OPS,
        record: Record::Full,
    },
    Vector {
        name: "linalg::quaternion_products",
        compute: quaternion_products,
        tolerance: BASIC_OPS,
        record: Record::Full,
    },
    Vector {
        name: "linalg::quaternion_integration",
        compute: quaternion_integration,
        tolerance: LIBM,
        record: Record::Full,
    },
    Vector {
        name: "linalg::so3_exp_log_euler",
        compute: so3_exp_log_euler,
        tolerance: LIBM,
        record: Record::Full,
    },
];

// ----------------------------------------------------------------------------- inputs

fn random_matrix<const R: usize, const C: usize>(rng: &mut Lcg) -> Matrix<f32, R, C> {
    Matrix::from_fn(|_, _| rng.next_f32())
}

fn random_vector3(rng: &mut Lcg) -> Vector3<f32> {
    Vector3::new(rng.next_f32(), rng.next_f32(), rng.next_f32())
}

/// A well-conditioned SPD 9×9: `B Bᵀ / 9 + I` (eigenvalues in [1, 1 + ‖B‖²/9]).
fn spd_9x9(seed: u32) -> Matrix9<f32> {
    let mut rng = Lcg::new(seed);
    let b: Matrix9<f32> = random_matrix(&mut rng);
    b.mul_transpose(&b) * (1.0 / 9.0) + Matrix9::identity()
}

fn push_matrix<const R: usize, const C: usize>(s: &mut dyn Sink, m: &Matrix<f32, R, C>) {
    for row in &m.data {
        s.extend(row);
    }
}

fn push_quaternion(s: &mut dyn Sink, q: &Quaternion<f32>) {
    s.extend(&q.to_array());
}

/// ‖·‖∞ (max row sum of absolute values).
fn norm_inf<const R: usize, const C: usize>(m: &Matrix<f32, R, C>) -> f32 {
    let mut best = 0.0f32;
    for row in &m.data {
        best = best.max(row.iter().map(|x| x.abs()).sum());
    }
    best
}

/// The Cholesky factor `L` by value, whether `Cholesky::l` returns it by value or by
/// reference (linalg is changing that API while this runner is written).
fn lower_factor(c: &Cholesky<f32, 9>) -> Matrix9<f32> {
    let l = c.l();
    *core::borrow::Borrow::<Matrix9<f32>>::borrow(&l)
}

fn abs<const R: usize, const C: usize>(m: &Matrix<f32, R, C>) -> Matrix<f32, R, C> {
    m.map(|x| x.abs())
}

// ------------------------------------------------------------------- golden cases

fn matmul_9x9(s: &mut dyn Sink) {
    let mut rng = Lcg::new(1);
    let a: Matrix9<f32> = random_matrix(&mut rng);
    let b: Matrix9<f32> = random_matrix(&mut rng);
    push_matrix(s, &(a * b));
    push_matrix(s, &a.mul_transpose(&b));
    push_matrix(s, &a.transpose_mul(&b));
}

fn products_3x3(s: &mut dyn Sink) {
    let mut rng = Lcg::new(2);
    let a: Matrix3<f32> = random_matrix(&mut rng);
    let b: Matrix3<f32> = random_matrix(&mut rng);
    let v = random_vector3(&mut rng);
    let w = random_vector3(&mut rng);
    push_matrix(s, &(a * b));
    push_matrix(s, &(a * v));
    push_matrix(s, &v.cross(&w));
    s.push(v.dot(&w));
    s.push(v.norm());
    push_matrix(s, &v.normalize());
    push_matrix(s, &v.outer(&w));
    s.push(a.trace());
    s.push(a.determinant());
    s.push(a.quadratic_form(&v));
}

fn sandwich_9x9(s: &mut dyn Sink) {
    let mut rng = Lcg::new(3);
    let a: Matrix9<f32> = random_matrix(&mut rng);
    let p = spd_9x9(4);
    push_matrix(s, &a.sandwich(&p));
}

fn cholesky_solve_9x9(s: &mut dyn Sink) {
    let a = spd_9x9(5);
    let mut rng = Lcg::new(6);
    let b: Vector9<f32> = random_matrix(&mut rng);
    match a.cholesky() {
        Some(c) => {
            push_matrix(s, &lower_factor(&c));
            push_matrix(s, &c.solve(&b));
        }
        None => s.push(f32::NAN), // the host never gets here; a target that does fails
    }
}

fn spd_inverse_9x9(s: &mut dyn Sink) {
    match spd_9x9(7).try_inverse_spd() {
        Some(x) => push_matrix(s, &x),
        None => s.push(f32::NAN),
    }
}

fn lu_inverse_9x9(s: &mut dyn Sink) {
    let mut rng = Lcg::new(8);
    let a: Matrix9<f32> = random_matrix::<9, 9>(&mut rng) + Matrix9::identity() * 2.0;
    match a.try_inverse() {
        Some(x) => push_matrix(s, &x),
        None => s.push(f32::NAN),
    }
}

fn sqrt_wide_range(s: &mut dyn Sink) {
    let mut rng = Lcg::new(9);
    for k in -63i32..=63 {
        let scale = Real::powi(2.0f32, k); // exact power of two
        for _ in 0..8 {
            s.push(Real::sqrt(Real::abs(rng.next_f32()) * scale));
        }
    }
}

fn mul_add_random(s: &mut dyn Sink) {
    let mut rng = Lcg::new(10);
    for _ in 0..1000 {
        let (a, b, c) = (rng.next_f32(), rng.next_f32(), rng.next_f32());
        s.push(Real::mul_add(a, b, c));
    }
}

fn quaternion_products(s: &mut dyn Sink) {
    let mut rng = Lcg::new(11);
    let mut q = Quaternion::identity();
    for i in 0..200 {
        let p = Quaternion::new(
            rng.next_f32(),
            rng.next_f32(),
            rng.next_f32(),
            rng.next_f32(),
        );
        q = (q * p).normalize();
        if i % 20 == 19 {
            push_quaternion(s, &q);
            push_matrix(s, &q.rotate(&Vector3::new(1.0, -2.0, 0.5)));
            push_matrix(s, &q.to_rotation_matrix());
        }
    }
}

/// 10 s of exact integration at 500 Hz with a time-varying body rate (a tumbling
/// Crazyflie: up to ≈3 rad/s), sampled every 0.5 s.
fn quaternion_integration(s: &mut dyn Sink) {
    let dt = 0.002f32;
    let mut q = Quaternion::from_euler(0.1, -0.2, 0.3);
    for i in 0..5000 {
        let t = i as f32 * dt;
        // `Real::` explicitly: on the host, `t.sin()` would be std's (the system libm), not
        // the `libm` crate the target uses.
        let w = Vector3::new(2.0 * Real::sin(t), 1.5 * Real::cos(2.0 * t), 0.3);
        q = q.integrate(&w, dt);
        if i % 250 == 249 {
            push_quaternion(s, &q);
        }
    }
    let (r, p, y) = q.to_euler();
    s.extend(&[r, p, y]);
}

fn so3_exp_log_euler(s: &mut dyn Sink) {
    let mut rng = Lcg::new(12);
    for _ in 0..20 {
        let phi = random_vector3(&mut rng) * 3.0;
        let q = Quaternion::exp(&phi);
        push_quaternion(s, &q);
        push_matrix(s, &q.log());
        let r = linalg::so3::exp(&phi);
        push_matrix(s, &r);
        push_matrix(s, &linalg::so3::log(&r));
        let (a, b, c) = q.to_euler();
        s.extend(&[a, b, c]);
    }
}

// ------------------------------------------------------------ self-checking cases

fn sqrt_ieee() -> CaseResult {
    let sq = |x: f32| Real::sqrt(x);
    for k in 1..=4096u32 {
        let x = k as f32;
        if sq(x * x) != x {
            return Err("sqrt(k²) != k for a k ≤ 4096");
        }
    }
    // Correct rounding: sqrt(2) rounds to 0x3fb504f3 (1.41421354).
    if sq(2.0).to_bits() != 0x3fb5_04f3 {
        return Err("sqrt(2) not correctly rounded");
    }
    if sq(-0.0).to_bits() != 0x8000_0000 || sq(0.0).to_bits() != 0 {
        return Err("sqrt(±0) must be ±0");
    }
    if !sq(-1.0).is_nan() || !sq(f32::NAN).is_nan() || sq(f32::INFINITY) != f32::INFINITY {
        return Err("sqrt special values wrong");
    }
    // A subnormal input: 2⁻¹⁴⁸ → 2⁻⁷⁴ exactly; flush-to-zero mode would return 0.
    if sq(f32::from_bits(2)) != Real::powi(2.0f32, -74) {
        return Err("sqrt of a subnormal wrong (flush-to-zero on?)");
    }
    Ok(())
}

fn mul_add_fused() -> CaseResult {
    let e = f32::EPSILON;
    // (1 + ε)(1 − ε) − 1 = −ε² exactly when fused; the unfused form rounds it to 0.
    if Real::mul_add(1.0 + e, 1.0 - e, -1.0) != -(e * e) {
        return Err("mul_add is not fused");
    }
    if Real::mul_add(2.0f32, 3.0, 4.0) != 10.0 {
        return Err("mul_add(2, 3, 4) != 10");
    }
    Ok(())
}

/// The Cortex-M4F kernel of `Real::sym_rank2_sub9` against the plain arithmetic, bit for
/// bit (every entry and the returned sum), on random symmetric inputs with special values
/// (±0, subnormals, ±∞, NaN, huge entries) planted in `p`, `k` and `w`.
// Index loops: each entry is written at (i, j) and its mirror (j, i).
#[allow(clippy::needless_range_loop)]
fn sym_rank2_sub9_bits() -> CaseResult {
    const SPECIAL: [f32; 8] = [
        0.0,
        -0.0,
        1.0e-40,
        -3.0e-39,
        f32::INFINITY,
        f32::NEG_INFINITY,
        f32::NAN,
        3.0e38,
    ];
    let mut rng = Lcg::new(19);
    for case in 0..64u32 {
        let mut p = [[0.0f32; 9]; 9];
        let (mut k, mut w) = ([0.0f32; 9], [0.0f32; 9]);
        for i in 0..9 {
            for j in i..9 {
                let v = rng.next_f32() * 2.0;
                p[i][j] = v;
                p[j][i] = v;
            }
            k[i] = rng.next_f32();
            w[i] = rng.next_f32() * 3.0;
        }
        if case % 2 == 1 {
            let pick = |r: &mut Lcg| SPECIAL[(r.next_u32() % 8) as usize];
            let (i, j) = ((rng.next_u32() % 9) as usize, (rng.next_u32() % 9) as usize);
            let v = pick(&mut rng);
            p[i][j] = v;
            p[j][i] = v;
            k[(rng.next_u32() % 9) as usize] = pick(&mut rng);
            w[(rng.next_u32() % 9) as usize] = pick(&mut rng);
        }
        let mut q = p;
        let a = <f32 as Real>::sym_rank2_sub9(&mut p, &k, &w);
        let b = linalg::sym_rank2_sub9_generic(&mut q, &k, &w);
        let same = |x: f32, y: f32| x.to_bits() == y.to_bits();
        if !same(a, b) {
            return Err("sym_rank2_sub9: sum differs from the plain arithmetic");
        }
        if !p
            .iter()
            .flatten()
            .zip(q.iter().flatten())
            .all(|(x, y)| same(*x, *y))
        {
            return Err("sym_rank2_sub9: an entry differs from the plain arithmetic");
        }
    }
    Ok(())
}

fn cholesky_9x9_residual() -> CaseResult {
    let a = spd_9x9(5);
    let mut rng = Lcg::new(6);
    let b: Vector9<f32> = random_matrix(&mut rng);
    let c = a.cholesky().ok_or("SPD matrix rejected")?;
    let x = c.solve(&b);
    let r = b - a * x;
    let l = abs(&lower_factor(&c));
    let llx = l * (l.transpose() * abs(&x));
    let axb = abs(&a) * abs(&x) + abs(&b);
    if !x.is_finite()
        || norm_inf(&r) > tolerances::cholesky_residual_bound(9, norm_inf(&llx), norm_inf(&axb))
    {
        return Err("‖b − A x‖∞ above the Higham bound");
    }
    // cholesky_solve must agree with the factor's solve.
    match linalg::decomp::cholesky_solve(&a, &b) {
        Some(y) if y == x => Ok(()),
        _ => Err("cholesky_solve differs from Cholesky::solve"),
    }
}

fn spd_inverse_9x9_residual() -> CaseResult {
    let a = spd_9x9(7);
    let x = a.try_inverse_spd().ok_or("SPD matrix rejected")?;
    if x != x.transpose() {
        return Err("SPD inverse not exactly symmetric");
    }
    let r = a * x - Matrix9::identity();
    let kappa = norm_inf(&a) * norm_inf(&x);
    let ax = abs(&a) * abs(&x);
    if norm_inf(&r) > tolerances::spd_inverse_residual_bound(9, kappa, norm_inf(&ax)) {
        return Err("‖A X − I‖∞ above the bound");
    }
    Ok(())
}

fn singular_rejected() -> CaseResult {
    // Rank 8: the last row repeats the first.
    let mut a = spd_9x9(13);
    a.data[8] = a.data[0];
    if a.try_inverse().is_some() || a.lu().is_some() {
        return Err("singular matrix accepted by LU");
    }
    let mut n = spd_9x9(14);
    n.data[4][4] = f32::NAN;
    if n.cholesky().is_some() || n.try_inverse_spd().is_some() {
        return Err("NaN matrix accepted by Cholesky");
    }
    if (-Matrix9::<f32>::identity()).cholesky().is_some() {
        return Err("negative definite matrix accepted by Cholesky");
    }
    Ok(())
}

fn quaternion_drift() -> CaseResult {
    // Constant rate about a fixed axis: the exact answer is exp(ω t).
    let w = Vector3::new(0.6f32, -0.8, 0.0) * 2.0; // |ω| = 2 rad/s
    let (dt, steps) = (0.002f32, 10_000usize);
    let mut q = Quaternion::identity();
    for _ in 0..steps {
        q = q.integrate(&w, dt);
    }
    if (q.norm() - 1.0).abs() > 4.0 * f32::EPSILON {
        return Err("integrated quaternion not unit");
    }
    // 20 s · 2 rad/s = 40 rad = 40 − 6·2π about the axis; build the exact rotation in f32
    // from its reduced angle (the reduction error, ≈ 1e-6 rad, is far below the bound).
    let reduced = 40.0f64 - 6.0 * core::f64::consts::TAU;
    let exact = Quaternion::from_axis_angle(&Vector3::new(0.6, -0.8, 0.0), reduced as f32);
    if q.angle_to(&exact) > tolerances::quaternion_drift_bound(steps) {
        return Err("integration drift above the bound");
    }
    Ok(())
}
