//! The simulated robot: a rigid-body model and the disturbances acting on it,
//! `M q'' + C q' + G = tau + d(t, q', tau)` (eq. 1).

use std::cell::{Cell, RefCell};

use usde_core::model::RobotModel;
use usde_core::{Matrix, Vector};

use crate::disturbance::{Additive, Friction};

/// The plant: the true model and the true disturbance.
#[derive(Debug, Clone)]
pub struct Plant<P, const N: usize> {
    /// The true rigid-body model.
    pub model: P,
    /// The friction of (28)-(30), if any.
    pub friction: Option<Friction<N>>,
    /// Additive disturbances.
    pub additive: Vec<Additive<N>>,
    /// The drive's torque limits `|tau_i| <= limit_i`, if it saturates (sampled runs).
    pub torque_limits: Option<Vector<N>>,
}

impl<P: RobotModel<N>, const N: usize> Plant<P, N> {
    /// The torque the drive applies for the command `tau`: clamped to its limits.
    pub fn applied(&self, tau: &Vector<N>) -> Vector<N> {
        match &self.torque_limits {
            Some(l) => tau.zip_map(l, |t, l| t.clamp(-l, l)),
            None => *tau,
        }
    }

    /// The friction torque (zero without friction).
    fn friction_torque(&self, qd: &Vector<N>, tau: &Vector<N>) -> Vector<N> {
        match &self.friction {
            Some(f) => f.torque(qd, tau),
            None => Vector::zeros(),
        }
    }

    /// The total disturbance `d` at time `t`, velocity `qd`, under torque `tau`.
    pub fn disturbance(&self, t: f64, qd: &Vector<N>, tau: &Vector<N>) -> Vector<N> {
        let mut d = self.friction_torque(qd, tau);
        for a in &self.additive {
            d += a.torque(t);
        }
        d
    }

    /// [`Plant::disturbance`], with the additive torques at `t` taken from `cache` (computed
    /// there if it holds another time): the same sums in the same order, so the same bits.
    pub fn disturbance_cached(
        &self,
        cache: &AdditiveCache<N>,
        t: f64,
        qd: &Vector<N>,
        tau: &Vector<N>,
    ) -> Vector<N> {
        let mut d = self.friction_torque(qd, tau);
        self.add_additive(cache, t, &mut d);
        d
    }

    /// `d` plus the additive torques at `t`, taken from `cache` (computed there if it holds
    /// another time), in their order.
    fn add_additive(&self, cache: &AdditiveCache<N>, t: f64, d: &mut Vector<N>) {
        if self.additive.is_empty() {
            return;
        }
        let mut held = cache.values.borrow_mut();
        if cache.t.get().to_bits() != t.to_bits() || held.len() != self.additive.len() {
            held.clear();
            held.extend(self.additive.iter().map(|a| a.torque(t)));
            cache.t.set(t);
        }
        for a in held.iter() {
            *d += a;
        }
    }

    /// Whether `self` and `other` have the same additive disturbances to the last bit, so that
    /// one's torques at a time may stand for the other's.
    pub fn same_additive(&self, other: &Self) -> bool {
        self.additive.len() == other.additive.len()
            && self
                .additive
                .iter()
                .zip(&other.additive)
                .all(|(a, b)| a.same_bits(b))
    }

    /// `q'' = M^-1 (tau + d - C q' - G)`; NaN if `M` is not positive definite.
    pub fn acceleration(&self, q: &Vector<N>, qd: &Vector<N>, tau_plus_d: &Vector<N>) -> Vector<N> {
        let (m, bias) = self.model.mass_and_bias(q, qd);
        let rhs = tau_plus_d - bias;
        cholesky_solve(&m, &rhs).unwrap_or_else(|| Vector::repeat(f64::NAN))
    }

    /// [`Plant::acceleration`] under `tau + disturbance_cached(cache, t, q', tau)` for several
    /// runs at once, each lane with its own plant, state and torque and the bits of the scalar
    /// path: each lane's mass matrix, bias and friction, the additive torques from
    /// `caches[lane]` (several lanes may share one when [`Plant::same_additive`]), and one
    /// struct-of-arrays solve ([`cholesky_solve_lanes`]). The gain is the overlap: each lane's
    /// chain of square roots and divisions is independent of the others', and the processor
    /// runs them side by side (`BENCHMARKS.md`).
    pub fn acceleration_lanes<const L: usize>(
        plants: &[&Self; L],
        caches: [&AdditiveCache<N>; L],
        t: f64,
        q: &[Vector<N>; L],
        qd: &[Vector<N>; L],
        tau: &[Vector<N>; L],
    ) -> [Vector<N>; L] {
        let mut m = [Matrix::<N>::zeros(); L];
        let mut bias = [Vector::<N>::zeros(); L];
        for k in 0..L {
            (m[k], bias[k]) = plants[k].model.mass_and_bias(&q[k], &qd[k]);
        }
        let mut rhs = [Vector::<N>::zeros(); L];
        for k in 0..L {
            let mut d = plants[k].friction_torque(&qd[k], &tau[k]);
            plants[k].add_additive(caches[k], t, &mut d);
            rhs[k] = (tau[k] + d) - bias[k];
        }
        cholesky_solve_lanes(&m, &rhs).map(|x| x.unwrap_or_else(|| Vector::repeat(f64::NAN)))
    }
}

/// The additive torques of a plant at the last time asked. A sampled run asks three times per
/// RK4 step for two (the second and third stages share `t + h/2`), and at a tick's record and
/// first stage for the same `t`: the sine of a disturbance is then computed once per time
/// instead of once per call. Runs stepped in lockstep whose plants have the same additive
/// disturbances ([`Plant::same_additive`]) share one, asking for the same times.
#[derive(Debug)]
pub struct AdditiveCache<const N: usize> {
    t: Cell<f64>,
    values: RefCell<Vec<Vector<N>>>,
}

impl<const N: usize> AdditiveCache<N> {
    /// An empty cache (holding no time).
    pub fn new() -> Self {
        Self {
            t: Cell::new(f64::NAN),
            values: RefCell::new(Vec::new()),
        }
    }
}

impl<const N: usize> Default for AdditiveCache<N> {
    fn default() -> Self {
        Self::new()
    }
}

/// `M^-1 b` for a symmetric positive definite `M` by Cholesky, `None` if `M` is not positive
/// definite. The floating-point operations are nalgebra's (`m.cholesky()?.solve(b)`, 0.33), one
/// for one and in the same order, so the result is the same to the last bit (a test checks it
/// for 1 to 10 joints); only the loops have fixed bounds, which the compiler unrolls (nalgebra's
/// run over dynamic views: about four fifths of a SCARA plant step's cost went there).
pub fn cholesky_solve<const N: usize>(m: &Matrix<N>, b: &Vector<N>) -> Option<Vector<N>> {
    // The factor, column by column: L[i][j] for i >= j (the upper part is never read).
    let mut l = *m;
    for j in 0..N {
        for k in 0..j {
            let factor = -l[(j, k)];
            for i in j..N {
                l[(i, j)] += factor * l[(i, k)];
            }
        }
        let diag = l[(j, j)];
        // nalgebra's `try_sqrt`: none for zero, negative or NaN.
        if diag.is_nan() || diag <= 0.0 {
            return None;
        }
        let denom = diag.sqrt();
        l[(j, j)] = denom;
        for i in j + 1..N {
            l[(i, j)] /= denom;
        }
    }
    // L y = b, forward.
    let mut x = *b;
    for i in 0..N {
        let coeff = x[i] / l[(i, i)];
        x[i] = coeff;
        for r in i + 1..N {
            x[r] += -coeff * l[(r, i)];
        }
    }
    // L^T x = y, backward.
    for i in (0..N).rev() {
        x[i] = (x[i] - dot_below(&l, &x, i)) / l[(i, i)];
    }
    Some(x)
}

/// `sum over r > i of L[r][i] x[r]`, as nalgebra's dot product takes it (eight accumulators from
/// 8 entries on), for the backward solve.
#[inline(always)]
fn dot_below<const N: usize>(l: &Matrix<N>, x: &Vector<N>, i: usize) -> f64 {
    let len = N - 1 - i;
    let mut dot = 0.0;
    let mut acc = [0.0; 8];
    let mut r = 0;
    while len - r >= 8 {
        for (a, acc) in acc.iter_mut().enumerate() {
            *acc += l[(i + 1 + r + a, i)] * x[i + 1 + r + a];
        }
        r += 8;
    }
    dot += acc[0] + acc[4];
    dot += acc[1] + acc[5];
    dot += acc[2] + acc[6];
    dot += acc[3] + acc[7];
    for r in r..len {
        dot += l[(i + 1 + r, i)] * x[i + 1 + r];
    }
    dot
}

/// [`cholesky_solve`] of `L` systems at once, struct-of-arrays: every operation of the scalar
/// solve, in its order, applied to each lane in turn, so that each lane's result is the scalar
/// one to the last bit (square roots and divisions are correctly rounded, in a vector register
/// or not) while the lanes' dependency chains overlap. For stepping several runs in lockstep
/// ([`Plant::acceleration_lanes`]).
pub fn cholesky_solve_lanes<const N: usize, const L: usize>(
    m: &[Matrix<N>; L],
    b: &[Vector<N>; L],
) -> [Option<Vector<N>>; L] {
    let mut l = *m;
    let mut ok = [true; L];
    for j in 0..N {
        for k in 0..j {
            let mut factor = [0.0; L];
            for (f, l) in factor.iter_mut().zip(&l) {
                *f = -l[(j, k)];
            }
            for i in j..N {
                for (lane, f) in l.iter_mut().zip(&factor) {
                    lane[(i, j)] += f * lane[(i, k)];
                }
            }
        }
        for (lane, ok) in l.iter_mut().zip(&mut ok) {
            let diag = lane[(j, j)];
            if diag.is_nan() || diag <= 0.0 {
                *ok = false;
            }
            lane[(j, j)] = diag.sqrt();
        }
        for i in j + 1..N {
            for lane in l.iter_mut() {
                lane[(i, j)] /= lane[(j, j)];
            }
        }
    }
    let mut x = *b;
    for i in 0..N {
        for (x, l) in x.iter_mut().zip(&l) {
            let coeff = x[i] / l[(i, i)];
            x[i] = coeff;
            for r in i + 1..N {
                x[r] += -coeff * l[(r, i)];
            }
        }
    }
    for i in (0..N).rev() {
        for (x, l) in x.iter_mut().zip(&l) {
            x[i] = (x[i] - dot_below(l, x, i)) / l[(i, i)];
        }
    }
    std::array::from_fn(|k| ok[k].then_some(x[k]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn same_as_nalgebra<const N: usize>(rng: &mut rand_chacha::ChaCha8Rng) {
        for _ in 0..200 {
            let a = Matrix::<N>::from_fn(|_, _| rng.gen_range(-1.0..1.0));
            let m = a * a.transpose() + Matrix::<N>::identity() * rng.gen_range(1e-6..1.0);
            let b = Vector::<N>::from_fn(|_, _| rng.gen_range(-10.0..10.0));
            let ours = cholesky_solve(&m, &b).expect("positive definite");
            let theirs = m.cholesky().unwrap().solve(&b);
            for i in 0..N {
                assert_eq!(ours[i].to_bits(), theirs[i].to_bits(), "N = {N}, entry {i}");
            }
        }
        // Not positive definite: both refuse.
        let m = -Matrix::<N>::identity();
        assert!(cholesky_solve(&m, &Vector::<N>::zeros()).is_none());
        assert!(m.cholesky().is_none());
        let mut nan = Matrix::<N>::identity();
        nan[(N - 1, N - 1)] = f64::NAN;
        assert!(cholesky_solve(&nan, &Vector::<N>::zeros()).is_none());
        assert!(nan.cholesky().is_none());
    }

    #[test]
    fn the_cached_disturbance_is_the_plain_one_to_the_last_bit() {
        use crate::disturbance::{Additive, Friction, FrictionSign};
        let plant = Plant {
            model: usde_core::model::Scara::paper(),
            friction: Some(Friction {
                ell: 0.1,
                zeta: Vector::<2>::new(0.541, 0.876),
                psi: Vector::<2>::new(0.0676, 0.088),
                sign: FrictionSign::Paper,
            }),
            additive: vec![
                Additive::Sine {
                    amplitude: Vector::<2>::new(0.5, 0.3),
                    frequency: 3.33,
                },
                Additive::Constant {
                    value: Vector::<2>::new(0.1, -0.2),
                },
                Additive::Sine {
                    amplitude: Vector::<2>::new(1e-3, 2.0),
                    frequency: 0.7,
                },
            ],
            torque_limits: None,
        };
        let cache = AdditiveCache::new();
        let (qd, tau) = (Vector::<2>::new(0.3, -0.01), Vector::<2>::new(2.0, -0.4));
        // Times repeated and not, as RK4 asks for them; each answer equals the plain one.
        for t in [0.0, 0.0, 1e-4, 1e-4, 2e-4, 0.0, 7.3, 7.3, -0.0] {
            let cached = plant.disturbance_cached(&cache, t, &qd, &tau);
            let plain = plant.disturbance(t, &qd, &tau);
            assert_eq!(cached.map(f64::to_bits), plain.map(f64::to_bits), "t = {t}");
        }
    }

    fn lanes_same_as_scalar<const N: usize>(rng: &mut rand_chacha::ChaCha8Rng) {
        use rand::Rng;
        let mut m = [Matrix::<N>::zeros(); 4];
        let mut b = [Vector::<N>::zeros(); 4];
        for k in 0..4 {
            let a = Matrix::<N>::from_fn(|_, _| rng.gen_range(-1.0..1.0));
            m[k] = a * a.transpose() + Matrix::<N>::identity() * 1e-3;
            b[k] = Vector::<N>::from_fn(|_, _| rng.gen_range(-5.0..5.0));
        }
        // One lane not positive definite.
        m[2][(0, 0)] = -1.0;
        let lanes = cholesky_solve_lanes(&m, &b);
        for k in 0..4 {
            let one = cholesky_solve(&m[k], &b[k]);
            assert_eq!(lanes[k].is_some(), one.is_some(), "lane {k}");
            if let (Some(x), Some(y)) = (lanes[k], one) {
                for i in 0..N {
                    assert_eq!(x[i].to_bits(), y[i].to_bits(), "N {N}, lane {k}, {i}");
                }
            }
        }
        assert!(lanes[2].is_none());
    }

    #[test]
    fn the_lanes_solve_is_the_scalar_one_to_the_last_bit() {
        use rand::SeedableRng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
        for _ in 0..200 {
            lanes_same_as_scalar::<1>(&mut rng);
            lanes_same_as_scalar::<2>(&mut rng);
            lanes_same_as_scalar::<3>(&mut rng);
            lanes_same_as_scalar::<7>(&mut rng);
            lanes_same_as_scalar::<10>(&mut rng);
        }
    }

    #[test]
    fn cholesky_solve_is_nalgebras_to_the_last_bit() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        same_as_nalgebra::<1>(&mut rng);
        same_as_nalgebra::<2>(&mut rng);
        same_as_nalgebra::<3>(&mut rng);
        same_as_nalgebra::<6>(&mut rng);
        same_as_nalgebra::<7>(&mut rng);
        same_as_nalgebra::<8>(&mut rng);
        same_as_nalgebra::<9>(&mut rng);
        same_as_nalgebra::<10>(&mut rng);
    }
}
