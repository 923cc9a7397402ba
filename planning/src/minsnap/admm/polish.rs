//! Solution polishing (Stellato et al. 2020, §4.1): guess the active rows from the ADMM
//! iterates, solve the equality-constrained QP on them exactly, and accept the result if
//! it passes the solver's own termination test.
//!
//! The equality QP `min ½ξᵀP̄ξ + q̄ᵀξ s.t. Ā_A ξ = b_A` is solved by its range-space form
//! (Nocedal & Wright 2006, §16.2) with the Cholesky factor P̄ = L Lᵀ computed once in
//! [`Admm::new`](super::Admm::new): W = Ā_A L⁻ᵀ, (W Wᵀ) λ = −b_A − W L⁻¹q̄,
//! ξ = −L⁻ᵀ L⁻¹(q̄ + Ā_Aᵀλ). OSQP regularises its polishing system instead (it allows a
//! singular P̄); here P̄ must be positive definite, otherwise there is no polishing.
//!
//! The result depends only on the guessed active set, so a set that failed once is not
//! tried again until the guess changes. A failed attempt leaves the ADMM iterates as they
//! were: the iteration sequence (and so every infeasibility certificate) is that of plain
//! ADMM; polishing only ends a feasible solve earlier and more accurately.

use super::{Admm, QpData};
use linalg::Real;

/// Side of a row in the active-set guess.
pub(super) const INACTIVE: i8 = 0;
/// Active-set steps per polishing attempt.
const PASSES: usize = 6;
const LOWER: i8 = -1;
const UPPER: i8 = 1;

/// Lower Cholesky factor of the dense P̄ (from its upper-triangle CSC), or `None` when a
/// pivot is not positive and finite, or below `N·ε` times the largest diagonal entry.
pub(super) fn cholesky<T: Real, const N: usize>(d: &QpData<'_, T>) -> Option<[[T; N]; N]> {
    let mut a = [[T::ZERO; N]; N];
    for j in 0..N {
        let (s, e) = (usize::from(d.p_colptr[j]), usize::from(d.p_colptr[j + 1]));
        for (&i, &v) in d.p_rowind[s..e].iter().zip(&d.p_val[s..e]) {
            let i = usize::from(i);
            a[i][j] = v;
            a[j][i] = v;
        }
    }
    let dmax = (0..N).fold(T::ZERO, |m, i| m.max(a[i][i].abs()));
    let tol = T::from_f64(N as f64) * T::EPSILON * dmax;
    for j in 0..N {
        let mut djj = a[j][j];
        for k in 0..j {
            djj -= a[j][k] * a[j][k];
        }
        if !(djj > tol && djj.is_finite()) {
            return None;
        }
        let ljj = djj.sqrt();
        a[j][j] = ljj;
        for i in (j + 1)..N {
            let mut s = a[i][j];
            for k in 0..j {
                s -= a[i][k] * a[j][k];
            }
            a[i][j] = s / ljj;
        }
        for k in (j + 1)..N {
            a[j][k] = T::ZERO;
        }
    }
    Some(a)
}

/// L v = b in place (L lower, dense).
fn forward<T: Real, const N: usize>(l: &[[T; N]; N], v: &mut [T; N]) {
    for i in 0..N {
        let mut s = v[i];
        for k in 0..i {
            s -= l[i][k] * v[k];
        }
        v[i] = s / l[i][i];
    }
}

/// Lᵀ v = b in place.
fn backward<T: Real, const N: usize>(l: &[[T; N]; N], v: &mut [T; N]) {
    for i in (0..N).rev() {
        let mut s = v[i];
        for k in (i + 1)..N {
            s -= l[k][i] * v[k];
        }
        v[i] = s / l[i][i];
    }
}

impl<'a, T: Real, const N: usize, const M: usize, const K: usize> Admm<'a, T, N, M, K> {
    /// The active-set guess of OSQP's polishing from the current iterates: lower-active
    /// where `z − l < −y`, upper-active where `u − z < y`. Stored in `self.guess`;
    /// `false` if it is the set tried last in this solve or has more rows than variables.
    fn guess_changed(&mut self) -> bool {
        let mut changed = false;
        let mut count = 0usize;
        for i in 0..M {
            let (z, y) = (self.z[i], self.y[i]);
            let side = if z - self.l[i] < -y {
                LOWER
            } else if self.u[i] - z < y {
                UPPER
            } else {
                INACTIVE
            };
            if side != INACTIVE {
                count += 1;
            }
            changed |= side != self.guess[i];
            self.guess[i] = side;
        }
        let fresh = !self.guess_tried;
        self.guess_tried = true;
        (changed || fresh) && count <= N
    }

    /// Try to finish the solve by polishing (module docs): `true` when the polished
    /// iterates passed the termination test (they are then the solver's iterates).
    ///
    /// From the ADMM guess, up to [`PASSES`] primal-dual active-set steps (Hintermüller,
    /// Ito & Kunisch 2002, "The primal-dual active set strategy as a semismooth Newton
    /// method", SIAM J. Optim. 13): solve on the set, then drop the rows whose multiplier
    /// has the wrong sign and add the rows the solution violates; a set that no longer
    /// changes satisfies the KKT conditions and goes to the termination test.
    pub(super) fn polish(&mut self) -> bool {
        if self.chol.is_none() || !self.guess_changed() {
            return false;
        }
        let mut set = self.guess;
        for _ in 0..PASSES {
            let Some((xi, y, aty)) = self.equality_qp(&set) else {
                return false;
            };
            Self::a_mul(self.data, &xi, &mut self.ax);
            let mut next = set;
            let mut count = 0usize;
            for i in 0..M {
                let side = match set[i] {
                    UPPER if y[i] < T::ZERO => INACTIVE,
                    LOWER if y[i] > T::ZERO => INACTIVE,
                    INACTIVE if self.ax[i] > self.u[i] => UPPER,
                    INACTIVE if self.ax[i] < self.l[i] => LOWER,
                    side => side,
                };
                if side != INACTIVE {
                    count += 1;
                }
                next[i] = side;
            }
            if next == set {
                return self.accept(xi, y, aty);
            }
            if count > N {
                return false;
            }
            set = next;
        }
        false
    }

    /// Take (ξ, y) as the iterates if they pass the termination test (`self.ax` = Āξ,
    /// `aty` = Āᵀy); otherwise leave the iterates as they were.
    fn accept(&mut self, mut x: [T; N], mut y: [T; M], aty: [T; N]) -> bool {
        let saved = (self.prim_res, self.dual_res, self.prim_ok, self.dual_ok);
        let mut z = [T::ZERO; M];
        for i in 0..M {
            z[i] = self.ax[i].max(self.l[i]).min(self.u[i]);
        }
        // swapped in, and back out on failure (x, y, z then hold the candidate again)
        core::mem::swap(&mut self.x, &mut x);
        core::mem::swap(&mut self.y, &mut y);
        core::mem::swap(&mut self.z, &mut z);
        self.aty = aty;
        if self.iterates_finite() && self.converged_products() {
            return true;
        }
        core::mem::swap(&mut self.x, &mut x);
        core::mem::swap(&mut self.y, &mut y);
        core::mem::swap(&mut self.z, &mut z);
        (self.prim_res, self.dual_res, self.prim_ok, self.dual_ok) = saved;
        false
    }

    /// The solution ξ and multipliers y (zero off the set) of the equality QP on the rows
    /// of `set` at their active bound, and Āᵀy; `None` if the set has more rows than
    /// variables or its rows are dependent.
    fn equality_qp(&self, set: &[i8; M]) -> Option<([T; N], [T; M], [T; N])> {
        let l = self.chol.as_ref()?;
        let d = self.data;
        // Rows of Ā in the active set, as dense rows.
        let mut rows = [0usize; N];
        let mut pos = [u16::MAX; M];
        let mut na = 0;
        for i in 0..M {
            if set[i] != INACTIVE {
                *rows.get_mut(na)? = i;
                pos[i] = u16::try_from(na).ok()?;
                na += 1;
            }
        }
        let mut w = [[T::ZERO; N]; N];
        for j in 0..N {
            let (s, e) = (usize::from(d.a_colptr[j]), usize::from(d.a_colptr[j + 1]));
            for (&i, &v) in d.a_rowind[s..e].iter().zip(&d.a_val[s..e]) {
                if let Some(r) = pos
                    .get(usize::from(i))
                    .and_then(|&p| w.get_mut(usize::from(p)))
                {
                    r[j] = v;
                }
            }
        }
        let raw = w;
        // t = L⁻¹ q̄, W = Ā_A L⁻ᵀ (row by row: L wᵣ = āᵣ)
        let mut t = self.q;
        if t.iter().any(|v| *v != T::ZERO) {
            forward(l, &mut t);
        }
        for r in w.iter_mut().take(na) {
            forward(l, r);
        }
        // rhs −b_A − W t; then S = W Wᵀ (lower part) over W, last row first (row a of S
        // needs rows ≤ a of W), and its Cholesky factor in place
        let mut lam = [T::ZERO; N];
        let dot = |a: &[T; N], b: &[T; N]| (0..N).fold(T::ZERO, |acc, k| acc + a[k] * b[k]);
        for a in 0..na {
            let r = rows[a];
            let bound = if set[r] == LOWER {
                self.l[r]
            } else {
                self.u[r]
            };
            lam[a] = -bound - dot(&w[a], &t);
        }
        for a in (0..na).rev() {
            let mut row = [T::ZERO; N];
            for b in 0..=a {
                row[b] = dot(&w[a], &w[b]);
            }
            w[a] = row;
        }
        let s = &mut w;
        let smax = (0..na).fold(T::ZERO, |m, a| m.max(s[a][a]));
        let tol = T::from_f64(N as f64) * T::EPSILON * smax;
        for j in 0..na {
            let mut djj = s[j][j];
            for k in 0..j {
                djj -= s[j][k] * s[j][k];
            }
            if !(djj > tol && djj.is_finite()) {
                // dependent active rows: not this set
                return None;
            }
            let ljj = djj.sqrt();
            s[j][j] = ljj;
            for i in (j + 1)..na {
                let mut v = s[i][j];
                for k in 0..j {
                    v -= s[i][k] * s[j][k];
                }
                s[i][j] = v / ljj;
            }
        }
        for i in 0..na {
            let mut v = lam[i];
            for k in 0..i {
                v -= s[i][k] * lam[k];
            }
            lam[i] = v / s[i][i];
        }
        for i in (0..na).rev() {
            let mut v = lam[i];
            for k in (i + 1)..na {
                v -= s[k][i] * lam[k];
            }
            lam[i] = v / s[i][i];
        }
        // Āᵀy from the active rows, in increasing row order as a CSC column sum takes them
        // (the other rows' products are zero); ξ = −P̄⁻¹ (q̄ + Āᵀy) = −L⁻ᵀ L⁻¹ (q̄ + Āᵀy)
        let mut y = [T::ZERO; M];
        let mut aty = [T::ZERO; N];
        for a in 0..na {
            y[rows[a]] = lam[a];
            for k in 0..N {
                aty[k] += raw[a][k] * lam[a];
            }
        }
        let mut xi = [T::ZERO; N];
        for k in 0..N {
            xi[k] = self.q[k] + aty[k];
        }
        forward(l, &mut xi);
        backward(l, &mut xi);
        for v in xi.iter_mut() {
            *v = -*v;
        }
        Some((xi, y, aty))
    }
}
