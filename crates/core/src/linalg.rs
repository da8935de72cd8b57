//! The two matrix functions the sampled NDO needs, for fixed-size matrices and without heap or
//! `std` (nalgebra offers neither for const-generic sizes in `no_std`).

use crate::{Matrix, Real};

/// `exp(A)` by scaling and squaring with a degree-16 Taylor polynomial: `A` is scaled by `2^-s`
/// until its 1-norm is below 1/2, where the truncation error is below `2^-16 / 16! ~ 1e-18`
/// relative, then squared `s` times.
pub fn expm<T: Real, const N: usize>(a: &Matrix<N, T>) -> Matrix<N, T> {
    let norm = one_norm(a);
    let half = T::of(0.5);
    let mut s = 0u32;
    let mut scale = T::one();
    while norm * scale > half && s < 64 {
        scale *= half;
        s += 1;
    }
    let x = a * scale;
    // Horner: I + x (I + x/2 (I + x/3 (...)))
    let id = Matrix::<N, T>::identity();
    let mut e = id;
    for k in (1..=16).rev() {
        e = id + x * e / T::of(k as f64);
    }
    for _ in 0..s {
        e = e * e;
    }
    e
}

/// The spectral radius `max |lambda(A)|`, by repeated squaring: `||A^(2^j)||^(2^-j)` with the
/// powers renormalized at every step. 40 squarings give a relative accuracy near `1e-12` on a
/// well-conditioned eigenbasis.
pub fn spectral_radius<T: Real, const N: usize>(a: &Matrix<N, T>) -> T {
    let n0 = one_norm(a);
    if n0 == T::zero() || !n0.is_finite() {
        return n0;
    }
    let two = T::of(2.0);
    let mut p = a / n0;
    let mut log_norm = n0.ln(); // ln ||A^(2^j)|| with p = A^(2^j) / ||A^(2^j)||
    let mut exponent = T::one(); // 2^j
    for _ in 0..40 {
        let sq = p * p;
        let n = one_norm(&sq);
        if n == T::zero() || !n.is_finite() {
            break;
        }
        p = sq / n;
        log_norm = two * log_norm + n.ln();
        exponent *= two;
    }
    (log_norm / exponent).exp()
}

/// The 1-norm (largest column sum); NaN if any entry is NaN.
fn one_norm<T: Real, const N: usize>(a: &Matrix<N, T>) -> T {
    let mut worst = T::zero();
    for c in a.column_iter() {
        let mut sum = T::zero();
        for x in c.iter() {
            sum += x.abs();
        }
        if sum.is_nan() {
            return sum;
        }
        worst = worst.max(sum);
    }
    worst
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn expm_of_diagonal_and_rotation() {
        let d = Matrix::<2, f64>::new(-3.0, 0.0, 0.0, 0.5);
        let e = expm(&d);
        assert!((e[(0, 0)] / libm::exp(-3.0) - 1.0).abs() < 1e-14);
        assert!((e[(1, 1)] / libm::exp(0.5) - 1.0).abs() < 1e-14);
        // exp of [[0, -w], [w, 0]] is the rotation by w.
        let w = 2.5;
        let r = expm(&Matrix::<2>::new(0.0, -w, w, 0.0));
        assert!((r[(0, 0)] - libm::cos(w)).abs() < 1e-13);
        assert!((r[(1, 0)] - libm::sin(w)).abs() < 1e-13);
        // A stiff one: exp(-L Ts) with |L Ts| ~ 40.
        let big = expm(&Matrix::<2>::new(-40.0, 0.0, 0.0, -1.0));
        assert!((big[(0, 0)] / libm::exp(-40.0) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn spectral_radius_of_known_matrices() {
        let a = Matrix::<2>::new(2.0, 1.0, 0.0, -5.0); // eigenvalues 2, -5
        assert!((spectral_radius(&a) - 5.0).abs() < 1e-9);
        let r = Matrix::<2>::new(0.0, -3.0, 3.0, 0.0); // +-3i
        assert!((spectral_radius(&r) - 3.0).abs() < 1e-9);
    }
}
