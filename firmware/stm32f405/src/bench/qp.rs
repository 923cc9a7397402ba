//! The QP suites: the generated solvers of the course and slalom problems, and OSQP's
//! generated C as the slalom's peer (`--features osqp-c`).

use crate::Bench;
use core::hint::black_box;
use linalg::Vector3;
use planning::minsnap::{ReducedSolver, RowKind};
use qp_problems::{qp_course, qp_slalom};

/// The generated QP solvers: the equality-only course (pre-factored KKT re-solve for
/// a moved gate) and the slalom corridor problem (3 gates; ADMM per axis, cold start).
pub fn qp() -> bool {
    let mut ok = true;
    if let Ok(mut p) = qp_course::build::<f32>() {
        let gate = p
            .rows()
            .iter()
            .position(|r| matches!(r.kind, RowKind::Fixed { knot: 1, order: 0 }));
        if let (Some(gate), Some(k)) = (gate, qp_course::Kkt::<f32>::new(&p).ok()) {
            let mut b = Bench::new("planning/rfr/qp_course_resolve");
            b.state(&k);
            b.state(&p);
            for i in 0..16 {
                let g = Vector3::new(0.0, 0.5 + 1e-3 * (i % 7) as f32, 0.0);
                ok &= p.set_bounds(gate, g, g).is_ok();
                b.call(&mut || {
                    black_box(k.solve(black_box(&p)).ok());
                });
            }
            b.finish(format_args!(""));
        } else {
            ok = false;
        }
    } else {
        ok = false;
    }
    let Ok(mut p) = qp_slalom::build::<f32>() else {
        return false;
    };
    let red = qp_slalom::reduction();
    let data = qp_slalom::data();
    type Slalom<'a> = ReducedSolver<
        'a,
        f32,
        { qp_slalom::N },
        { qp_slalom::NF },
        { qp_slalom::NR },
        { qp_slalom::MI },
        { qp_slalom::K },
    >;
    let Ok(mut s) = Slalom::new(red, data) else {
        return false;
    };
    let mut b = Bench::new("planning/rfr/qp_slalom_solve");
    b.state(&s);
    b.state(&p);
    let mut iters = [0u32; 3];
    let mut solved = true;
    for _ in 0..4 {
        s.cold_start();
        b.call(&mut || {
            solved &= black_box(s.solve(black_box(&p))).is_ok();
        });
        for (a, it) in iters.iter_mut().enumerate() {
            *it += s.axis(a).iterations();
        }
    }
    ok &= solved;
    b.finish(format_args!(
        " iterations={} iter_x={} iter_y={} iter_z={}",
        iters.iter().sum::<u32>(),
        iters[0],
        iters[1],
        iters[2]
    ));
    ok &= slalom_gate_resolve(&mut s, &mut p);
    ok &= slalom_admm_only(&p, red, data);
    ok
}

/// On-board re-planning: the middle gate moves between calls and the slalom is re-solved
/// warm (each axis from its previous solution), from the state the cold solves left.
fn slalom_gate_resolve(
    s: &mut planning::minsnap::ReducedSolver<
        '_,
        f32,
        { qp_slalom::N },
        { qp_slalom::NF },
        { qp_slalom::NR },
        { qp_slalom::MI },
        { qp_slalom::K },
    >,
    p: &mut planning::minsnap::Problem<f32, { qp_slalom::N }, { qp_slalom::M }>,
) -> bool {
    let Some(gate) = p
        .rows()
        .iter()
        .position(|r| matches!(r.kind, RowKind::Fixed { knot: 4, order: 0 }))
    else {
        return false;
    };
    let g0 = p.rows()[gate].lower;
    let mut b = Bench::new("planning/rfr/qp_slalom_gate_resolve");
    b.state(s);
    b.state(p);
    let mut iters = [0u32; 3];
    let mut ok = true;
    for i in 0..16 {
        // gate offsets of up to ±3 cm in x and y, ±1 cm in z
        let k = (i % 7) as f32 - 3.0;
        let g = g0 + Vector3::new(0.01 * k, -0.008 * k, 0.003 * k);
        ok &= p.set_bounds(gate, g, g).is_ok();
        b.call(&mut || {
            ok &= black_box(s.solve(black_box(&*p))).is_ok();
        });
        for (a, it) in iters.iter_mut().enumerate() {
            *it += s.axis(a).iterations();
        }
    }
    ok &= p.set_bounds(gate, g0, g0).is_ok();
    b.finish(format_args!(
        " iterations={} iter_x={} iter_y={} iter_z={}",
        iters.iter().sum::<u32>(),
        iters[0],
        iters[1],
        iters[2]
    ));
    ok
}

/// rfr's ADMM alone on the reduced slalom QP (bounds reduced once outside the calls, no
/// recovery of the coefficients, no polishing): the like-for-like peer of OSQP's generated
/// C, which solves the same reduced QP.
fn slalom_admm_only(
    p: &planning::minsnap::Problem<f32, { qp_slalom::N }, { qp_slalom::M }>,
    red: &planning::minsnap::reduced::Reduction<'static, f32>,
    data: &'static planning::minsnap::admm::QpData<'static, f32>,
) -> bool {
    use planning::minsnap::admm::{Admm, Status};
    const NF: usize = qp_slalom::NF;
    const MI: usize = qp_slalom::MI;
    let rows = p.rows();
    let inf = planning::minsnap::admm::infty::<f32>();
    let mut l = [[0.0f32; MI]; 3];
    let mut u = [[0.0f32; MI]; 3];
    for axis in 0..3 {
        let mut bv = [0.0f32; NF];
        for (j, &r) in red.fix_rows.iter().enumerate() {
            bv[j] = rows[usize::from(r)].lower[axis];
        }
        for (i, &r) in red.ineq_rows.iter().enumerate() {
            let gb: f32 = (0..NF).map(|j| red.gmap[i * NF + j] * bv[j]).sum();
            let r = usize::from(r);
            let (lo, hi) = (rows[r].lower[axis], rows[r].upper[axis]);
            l[axis][i] = if lo <= -inf { -inf } else { lo - gb };
            u[axis][i] = if hi >= inf { inf } else { hi - gb };
        }
    }
    let Ok(mut admm) = Admm::<f32, { qp_slalom::NR }, MI, { qp_slalom::K }>::new(data) else {
        return false;
    };
    // OSQP's generated C (embedded mode) does not polish: compare the iteration alone.
    admm.set_polishing(false);
    let mut b = Bench::new("planning/rfr/qp_slalom_admm");
    b.state(&admm);
    let mut iters = [0u32; 3];
    let mut ok = true;
    for _ in 0..4 {
        b.call(&mut || {
            for (a, it) in iters.iter_mut().enumerate() {
                admm.cold_start();
                admm.update_bounds(&l[a], &u[a]);
                ok &= black_box(admm.solve()) == Status::Solved;
                *it += admm.iterations();
            }
        });
    }
    b.finish(format_args!(
        " iterations={} iter_x={} iter_y={} iter_z={}",
        iters.iter().sum::<u32>(),
        iters[0],
        iters[1],
        iters[2]
    ));
    ok
}

/// The OSQP-generated C solver of the same slalom QP (reduced by rfr's elimination, f32,
/// ε = 1e-4 as rfr's f32 tables), linked from `librfrosqp.a` (scripts/bench_osqp_c.py).
#[cfg(feature = "osqp-c")]
pub mod osqp_c {
    use crate::Bench;

    extern "C" {
        /// Cold-start solve of axis 0..2; ADMM iterations, or −1 if not solved.
        fn rfr_osqp_solve_axis(axis: i32) -> i32;
    }

    /// OSQP's `c_sqrt` in float builds is `sqrtf`; the FPU's `vsqrt.f32` serves it.
    #[no_mangle]
    extern "C" fn sqrtf(x: f32) -> f32 {
        linalg::Real::sqrt(x)
    }

    /// Four cold solves of all three axes, as rfr's `qp_slalom_solve`.
    pub fn slalom() -> bool {
        let mut b = Bench::new("planning/osqp-c/qp_slalom_solve");
        let mut iters = [0i32; 3];
        let mut ok = true;
        for _ in 0..4 {
            b.call(&mut || {
                for (a, it) in iters.iter_mut().enumerate() {
                    // SAFETY: a plain C function of the linked static library; it only
                    // touches the generated solver's own static workspace.
                    let n = unsafe { rfr_osqp_solve_axis(a as i32) };
                    ok &= n > 0;
                    *it += n;
                }
            });
        }
        b.finish(format_args!(
            " iterations={} iter_x={} iter_y={} iter_z={}",
            iters.iter().sum::<i32>(),
            iters[0],
            iters[1],
            iters[2]
        ));
        ok
    }
}
