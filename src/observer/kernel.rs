//! The arithmetic of one observer step, on the column arrays of nalgebra's fixed-size
//! matrices.
//!
//! Every loop here walks fixed-size arrays with iterators (`zip`), so there is no index for
//! the compiler to prove in range and no length check left at any opt-level: the step has
//! no panic path even at opt-level `"s"` or 1, where nalgebra's own product and indexing
//! keep their checks. Products accumulate into a vector that is needed anyway (the
//! prior, `Γ₀ u`), instead of into a fresh zero vector that is added afterwards.

use nalgebra::{RealField, SMatrix};

/// `acc += Σ_j m[:, j] · v[j]` over the columns `m` (column-major, as nalgebra stores it).
#[inline(always)]
pub(super) fn mul_add<T: RealField + Copy, const R: usize, const C: usize>(
    acc: &mut [T; R],
    m: &[[T; R]; C],
    v: &[T; C],
) {
    for (column, &x) in m.iter().zip(v) {
        for (a, &mij) in acc.iter_mut().zip(column) {
            *a += mij * x;
        }
    }
}

/// [`mul_add`] in two chains of additions half as long: the first half of the columns summed
/// into `acc`, the second into a sum of its own that is added at the end. For `Φ x̂`, on
/// the path from one sample's state to the next (see `LinearObserver::advance`).
#[inline(always)]
pub(super) fn mul_add_halves<T: RealField + Copy, const R: usize, const C: usize>(
    acc: &mut [T; R],
    m: &[[T; R]; C],
    v: &[T; C],
) {
    let mut second = [-T::zero(); R];
    for (j, (column, &x)) in m.iter().zip(v).enumerate() {
        let sum = if j < C / 2 { &mut *acc } else { &mut second };
        for (a, &mij) in sum.iter_mut().zip(column) {
            *a += mij * x;
        }
    }
    add(acc, &second);
}

/// `acc += v`.
#[inline(always)]
pub(super) fn add<T: RealField + Copy, const R: usize>(acc: &mut [T; R], v: &[T; R]) {
    for (a, &x) in acc.iter_mut().zip(v) {
        *a += x;
    }
}

/// [`mul_add`] over the columns that `used` marks: a column of zeros adds nothing, so it is
/// skipped (this differs from adding `0 · v[j]` only in the sign of a zero sum).
#[inline(always)]
pub(super) fn mul_add_used<T: RealField + Copy, const R: usize, const C: usize>(
    acc: &mut [T; R],
    m: &[[T; R]; C],
    v: &[T; C],
    used: &[bool; C],
) {
    for ((column, &x), &used) in m.iter().zip(v).zip(used) {
        if used {
            for (a, &mij) in acc.iter_mut().zip(column) {
                *a += mij * x;
            }
        }
    }
}

/// `acc −= Σ_j m[:, j] · v[j]` over the columns `used` marks: [`mul_add_used`] of `−v`,
/// bit for bit the same as subtracting (negation is exact, and `a + (−p)` is `a − p`).
#[inline(always)]
pub(super) fn mul_sub_used<T: RealField + Copy, const R: usize, const C: usize>(
    acc: &mut [T; R],
    m: &[[T; R]; C],
    v: &[T; C],
    used: &[bool; C],
) {
    mul_add_used(acc, m, &v.map(|x| -x), used);
}

/// `acc −= Σ_j m[:, j] · v[j]` summed in four interleaved partial sums `s0..s3` (columns
/// `j mod 4`), added as `(s0 + s1) + (s2 + s3)`, or with `halves_first` as `(s0 + s2) + (s1 +
/// s3)`. For `C x̂`, the observer's output: the state's path from one sample to the next runs
/// through this sum, and four chains of `C/4` additions are shorter than one of `C`. The
/// partial sums are the lanes of one SSE register in `f32`; where the last columns fill half
/// of one (6 states: `s0 = c₀x₀ + c₄x₄`, `s1 = c₁x₁ + c₅x₅`), LLVM adds the halves in one
/// shuffle and one addition but forms `s0 + s1` with shuffles and scalar products (callgrind,
/// 6-state `f32` estimator step: 263.5 → 256.5 instructions out of line, 261.5 → 251.5 in
/// criterion's loop). The two orders round differently in the last bits.
#[inline(always)]
pub(super) fn mul_sub_split<T: RealField + Copy, const R: usize, const C: usize>(
    acc: &mut [T; R],
    m: &[[T; R]; C],
    v: &[T; C],
    halves_first: bool,
) {
    let mut partial = [[-T::zero(); R]; 4];
    let (columns, values) = (m.chunks_exact(4), v.chunks_exact(4));
    let tail = columns.remainder().iter().zip(values.remainder());
    for (columns, values) in columns.zip(values) {
        for ((p, column), &x) in partial.iter_mut().zip(columns).zip(values) {
            for (s, &mij) in p.iter_mut().zip(column) {
                *s += mij * x;
            }
        }
    }
    for (p, (column, &x)) in partial.iter_mut().zip(tail) {
        for (s, &mij) in p.iter_mut().zip(column) {
            *s += mij * x;
        }
    }
    let [p0, p1, p2, p3] = partial;
    for ((((a, s0), s1), s2), s3) in acc.iter_mut().zip(p0).zip(p1).zip(p2).zip(p3) {
        *a -= if halves_first {
            (s0 + s2) + (s1 + s3)
        } else {
            (s0 + s1) + (s2 + s3)
        };
    }
}

/// The non-zero input columns of `Γ₀`, `Γ₁` and `D`, found at construction.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct InputColumns<const NU: usize> {
    pub(super) gamma0: [bool; NU],
    pub(super) gamma1: [bool; NU],
    pub(super) d: [bool; NU],
    /// The columns used in `Γ₀`, `Γ₁` or `D`, and whether `Γ₁` has a non-zero entry: for the
    /// stacked pass over the three, which only x86-64 makes (on the Cortex-M4F they would cost
    /// RAM, flash and two instructions a step).
    #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
    pub(super) held: [bool; NU],
    #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
    pub(super) first_order: bool,
}

impl<const NU: usize> InputColumns<NU> {
    pub(super) fn of<T: RealField + Copy, const NX: usize, const NY: usize>(
        gamma0: &SMatrix<T, NX, NU>,
        gamma1: &SMatrix<T, NX, NU>,
        d: &SMatrix<T, NY, NU>,
    ) -> Self {
        let (gamma0, gamma1) = (used_columns(&gamma0.data.0), used_columns(&gamma1.data.0));
        let d_used = used_columns(&d.data.0);
        Self {
            gamma0,
            gamma1,
            d: d_used,
            #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
            held: core::array::from_fn(|j| gamma0[j] || gamma1[j] || d_used[j]),
            #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
            first_order: gamma1.iter().any(|&u| u),
        }
    }

    /// No column used.
    pub(super) fn none() -> Self {
        Self {
            gamma0: [false; NU],
            gamma1: [false; NU],
            d: [false; NU],
            #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
            held: [false; NU],
            #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
            first_order: false,
        }
    }
}

/// Which columns of `m` have a non-zero entry.
pub(super) fn used_columns<T: RealField + Copy, const R: usize, const C: usize>(m: &[[T; R]; C]) -> [bool; C] {
    let mut used = [false; C];
    for (u, column) in used.iter_mut().zip(m) {
        *u = any_nonzero(column);
    }
    used
}

/// Whether an entry is non-zero. Out of line: construction-time code, and the 51 entries of
/// `Γ₀`, `Γ₁` and `D` tested inline were 1.0 KB of Cortex-M4F flash at 8 states.
#[inline(never)]
fn any_nonzero<T: RealField + Copy>(values: &[T]) -> bool {
    values.iter().any(|x| *x != T::zero())
}
