//! `linalg` against nalgebra `SMatrix` and faer, f32, at the sizes the flight code uses.
//!
//! Every routine gets its inputs through `black_box` and its result goes through
//! `black_box`, so neither constant folding nor dead-code elimination can remove work.
//! faer is called through its in-place, non-allocating API with buffers prepared outside
//! the timed loop (its best case; its `Mat` operators would also allocate). The timed
//! faer work includes copying the input into the work matrix, as linalg's and
//! nalgebra's by-value factorisations do.
#![allow(missing_docs)] // criterion's macros generate undocumented items
#![allow(clippy::unwrap_used, clippy::expect_used)] // setup code: a panic is a bench bug

use criterion::{criterion_group, criterion_main, Criterion};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::{cholesky::llt, lu::partial_pivoting as plu, matmul::matmul};
use faer::{Accum, Conj, Mat, Par};
use std::hint::black_box;

/// Deterministic, well-conditioned test data, row by row (the target benchmark's
/// generator, `bench_inputs::Lcg`).
fn entries(n: usize, seed: u32) -> Vec<f32> {
    bench_inputs::Lcg::new(seed).take(n * n).collect()
}

fn lin<const N: usize>(v: &[f32]) -> linalg::Matrix<f32, N, N> {
    linalg::Matrix::from_row_slice(v).unwrap()
}
fn nal<const N: usize>(v: &[f32]) -> nalgebra::SMatrix<f32, N, N> {
    nalgebra::SMatrix::from_row_slice(v)
}
fn fae(n: usize, v: &[f32]) -> Mat<f32> {
    Mat::from_fn(n, n, |i, j| v[i * n + j])
}

/// The 9×9 SPD matrix Bᵀ B + I of `bench_inputs::spd9` (a covariance-like innovation
/// matrix), row by row.
fn spd9() -> Vec<f32> {
    let a = bench_inputs::spd9(7);
    let mut v = Vec::with_capacity(81);
    for i in 0..9 {
        for j in 0..9 {
            v.push(a[(i, j)]);
        }
    }
    v
}

fn matmul_bench<const N: usize>(c: &mut Criterion) {
    let (va, vb) = (entries(N, 1), entries(N, 2));
    let mut g = c.benchmark_group(format!("matmul_{N}x{N}"));
    let (la, lb) = (lin::<N>(&va), lin::<N>(&vb));
    // By reference, as nalgebra's row below.
    g.bench_function("linalg", |b| {
        b.iter(|| black_box(black_box(&la) * black_box(&lb)))
    });
    let (na, nb) = (nal::<N>(&va), nal::<N>(&vb));
    g.bench_function("nalgebra", |b| {
        b.iter(|| black_box(black_box(&na) * black_box(&nb)))
    });
    let (fa, fb) = (fae(N, &va), fae(N, &vb));
    let mut out = Mat::<f32>::zeros(N, N);
    g.bench_function("faer", |b| {
        b.iter(|| {
            matmul(
                out.as_mut(),
                Accum::Replace,
                black_box(fa.as_ref()),
                black_box(fb.as_ref()),
                1.0,
                Par::Seq,
            );
            black_box(&out);
        })
    });
    g.finish();
}

fn sandwich_bench(c: &mut Criterion) {
    let (va, vp) = (entries(9, 3), spd9());
    let mut g = c.benchmark_group("sandwich_9x9");
    let (la, lp) = (lin::<9>(&va), lin::<9>(&vp));
    g.bench_function("linalg", |b| {
        b.iter(|| black_box(black_box(&la).sandwich(black_box(&lp))))
    });
    let mut out = la;
    g.bench_function("linalg_into", |b| {
        b.iter(|| {
            black_box(&la).sandwich_into(black_box(&lp), &mut out);
            black_box(&out);
        })
    });
    let (na, np) = (nal::<9>(&va), nal::<9>(&vp));
    // nalgebra has no symmetric A P Aᵀ; the idiomatic form is two products.
    g.bench_function("nalgebra", |b| {
        b.iter(|| {
            let a = black_box(&na);
            black_box(a * black_box(&np) * a.transpose())
        })
    });
    let (fa, fp) = (fae(9, &va), fae(9, &vp));
    let (mut ap, mut out) = (Mat::<f32>::zeros(9, 9), Mat::<f32>::zeros(9, 9));
    g.bench_function("faer", |b| {
        b.iter(|| {
            let a = black_box(fa.as_ref());
            matmul(
                ap.as_mut(),
                Accum::Replace,
                a,
                black_box(fp.as_ref()),
                1.0,
                Par::Seq,
            );
            matmul(
                out.as_mut(),
                Accum::Replace,
                ap.as_ref(),
                a.transpose(),
                1.0,
                Par::Seq,
            );
            black_box(&out);
        })
    });
    g.finish();
}

fn cholesky_solve_bench(c: &mut Criterion) {
    let va = spd9();
    let vb: Vec<f32> = entries(9, 4)[..9].to_vec();
    let mut g = c.benchmark_group("cholesky_solve_9x9");
    let la = lin::<9>(&va);
    let lb = linalg::Vector9::from_row_slice(&vb).unwrap();
    g.bench_function("linalg", |b| {
        b.iter(|| {
            let f = linalg::decomp::Cholesky::new(black_box(&la)).unwrap();
            black_box(f.solve(black_box(&lb)))
        })
    });
    let na = nal::<9>(&va);
    let nb = nalgebra::SVector::<f32, 9>::from_row_slice(&vb);
    g.bench_function("nalgebra", |b| {
        b.iter(|| {
            let f = black_box(na).cholesky().unwrap();
            black_box(f.solve(black_box(&nb)))
        })
    });
    let fa = fae(9, &va);
    let fb = Mat::<f32>::from_fn(9, 1, |i, _| vb[i]);
    let (mut work, mut x) = (Mat::<f32>::zeros(9, 9), Mat::<f32>::zeros(9, 1));
    let mut mem = MemBuffer::new(llt::factor::cholesky_in_place_scratch::<f32>(
        9,
        Par::Seq,
        Default::default(),
    ));
    let run = |work: &mut Mat<f32>, x: &mut Mat<f32>, mem: &mut MemBuffer| {
        work.copy_from(black_box(fa.as_ref()));
        x.copy_from(black_box(fb.as_ref()));
        let stack = MemStack::new(mem);
        llt::factor::cholesky_in_place(
            work.as_mut(),
            Default::default(),
            Par::Seq,
            stack,
            Default::default(),
        )
        .unwrap();
        llt::solve::solve_in_place_with_conj(
            work.as_ref(),
            Conj::No,
            x.as_mut(),
            Par::Seq,
            MemStack::new(&mut MemBuffer::new(faer::dyn_stack::StackReq::EMPTY)),
        );
    };
    // Check once that the three agree (catches a misused API).
    run(&mut work, &mut x, &mut mem);
    let want = linalg::decomp::Cholesky::new(&la).unwrap().solve(&lb);
    for i in 0..9 {
        assert!(
            (x[(i, 0)] - want[i]).abs() < 1e-3 * want.amax(),
            "faer Cholesky setup"
        );
    }
    g.bench_function("faer", |b| {
        b.iter(|| {
            run(&mut work, &mut x, &mut mem);
            black_box(&x);
        })
    });
    g.finish();
}

fn inverse_bench(c: &mut Criterion) {
    let va = entries(9, 5);
    let mut g = c.benchmark_group("inverse_9x9");
    let la = lin::<9>(&va);
    g.bench_function("linalg", |b| {
        b.iter(|| black_box(black_box(&la).try_inverse().unwrap()))
    });
    let na = nal::<9>(&va);
    g.bench_function("nalgebra", |b| {
        b.iter(|| black_box(black_box(&na).try_inverse().unwrap()))
    });
    let fa = fae(9, &va);
    let (mut work, mut out) = (Mat::<f32>::zeros(9, 9), Mat::<f32>::zeros(9, 9));
    let (mut fwd, mut bwd) = (vec![0usize; 9], vec![0usize; 9]);
    let req = plu::factor::lu_in_place_scratch::<usize, f32>(9, 9, Par::Seq, Default::default())
        .or(plu::inverse::inverse_scratch::<usize, f32>(9, Par::Seq));
    let mut mem = MemBuffer::new(req);
    let mut run = |work: &mut Mat<f32>, out: &mut Mat<f32>, mem: &mut MemBuffer| {
        work.copy_from(black_box(fa.as_ref()));
        let (_, perm) = plu::factor::lu_in_place(
            work.as_mut(),
            &mut fwd,
            &mut bwd,
            Par::Seq,
            MemStack::new(mem),
            Default::default(),
        );
        // The packed factor serves as both L (strict lower, unit diagonal) and U.
        plu::inverse::inverse(
            out.as_mut(),
            work.as_ref(),
            work.as_ref(),
            perm,
            Par::Seq,
            MemStack::new(mem),
        );
    };
    run(&mut work, &mut out, &mut mem);
    let want = la.try_inverse().unwrap();
    for i in 0..9 {
        for j in 0..9 {
            assert!(
                (out[(i, j)] - want[(i, j)]).abs() < 1e-3 * want.amax(),
                "faer LU setup"
            );
        }
    }
    g.bench_function("faer", |b| {
        b.iter(|| {
            run(&mut work, &mut out, &mut mem);
            black_box(&out);
        })
    });
    g.finish();
}

fn quaternion_bench(c: &mut Criterion) {
    let (p, q) = ((0.1f32, -0.4, 2.0), (-1.0f32, 0.3, 0.2));
    let (lp, lq) = (
        linalg::Quaternion::from_euler(p.0, p.1, p.2),
        linalg::Quaternion::from_euler(q.0, q.1, q.2),
    );
    let (np, nq) = (
        nalgebra::UnitQuaternion::from_euler_angles(p.0, p.1, p.2),
        nalgebra::UnitQuaternion::from_euler_angles(q.0, q.1, q.2),
    );
    let mut g = c.benchmark_group("quaternion_product");
    g.bench_function("linalg", |b| {
        b.iter(|| black_box(*black_box(&lp) * *black_box(&lq)))
    });
    g.bench_function("nalgebra", |b| {
        b.iter(|| black_box(black_box(&np) * black_box(&nq)))
    });
    g.finish();

    let lv = linalg::Vector3::new(0.3f32, -2.0, 1.0);
    let nv = nalgebra::Vector3::new(0.3f32, -2.0, 1.0);
    let mut g = c.benchmark_group("quaternion_rotate_vector");
    g.bench_function("linalg", |b| {
        b.iter(|| black_box(black_box(&lp).rotate(black_box(&lv))))
    });
    g.bench_function("nalgebra", |b| {
        b.iter(|| black_box(black_box(&np) * black_box(&nv)))
    });
    g.finish();
    // faer has no quaternions: these two groups compare linalg and nalgebra only.
}

criterion_group!(
    benches,
    matmul_bench::<3>,
    matmul_bench::<9>,
    sandwich_bench,
    cholesky_solve_bench,
    inverse_bench,
    quaternion_bench
);
criterion_main!(benches);
