/*
 * Glue between the benchmark firmware and the OSQP-generated C solver of the slalom QP
 * (issue 9 §2). scripts/bench_osqp_c.py generates the solver (osqp's codegen for the
 * reduced QP of planning's slalom problem, f32, embedded mode 1) and `rfr_osqp_bounds.h`
 * (the reduced bounds of the three axes), then compiles this file with them into
 * librfrosqp.a for the Cortex-M4F. Nothing of it is committed except this file.
 */
#include "osqp.h"
#include "qp_workspace.h"
#include "rfr_osqp_bounds.h"

/* Solves axis `axis` (0..2) from a cold start; returns the ADMM iterations, or −1 when
 * OSQP does not report "solved". */
int rfr_osqp_solve_axis(int axis)
{
    if (axis < 0 || axis > 2) {
        return -1;
    }
    if (osqp_update_data_vec(&qp_solver, OSQP_NULL, rfr_osqp_l[axis], rfr_osqp_u[axis]) != 0) {
        return -1;
    }
    osqp_cold_start(&qp_solver);
    osqp_solve(&qp_solver);
    if (qp_solver.info->status_val != OSQP_SOLVED) {
        return -1;
    }
    return (int)qp_solver.info->iter;
}
