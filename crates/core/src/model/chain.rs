//! Rigid-body dynamics of a serial chain of revolute and prismatic joints (fixed base), for arms
//! loaded from URDF. Everything is computed in the root frame, with stack-only buffers.
//!
//! For each joint `i` (root to tip) the world-frame unit twist `S_i` and, for each body, the
//! world-frame spatial inertia `I_b` follow from forward kinematics. Then, with the composite
//! inertia `Ic_i = sum_{b >= i} I_b`:
//!
//! * `M_ij = S_i^T Ic_max(i,j) S_j` (composite-rigid-body algorithm, CRBA);
//! * inverse dynamics by the recursive Newton-Euler algorithm (RNEA): `v_i = v_{i-1} + S_i q'_i`,
//!   `a_i = a_{i-1} + S_i q''_i + v_i x S_i q'_i` with `a_0 = -g`, `f_b = I_b a_b + v_b x* I_b v_b`,
//!   `tau_i = S_i^T sum_{b >= i} f_b`; `G(q)` is RNEA at `q' = q'' = 0`;
//! * the Coriolis matrix from the Christoffel symbols of `M`,
//!   `C_ij = sum_k 1/2 (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) q'_k`, with `dM/dq_k` in closed
//!   form: every twist and inertia beyond joint `k` moves rigidly with it
//!   (`dS/dq_k = S_k x S`, `dI/dq_k = S_k x* I - I S_k x`), so
//!   `dM_ij/dq_k = 0` for `k < min(i, j)`, `S_i^T (S_k x* Ic_j S_j)` for `i <= k < j`, and
//!   `S_i^T (S_k x* Ic_k S_j - Ic_k (S_k x S_j))` for `k >= max(i, j)`. This is the `C` for which
//!   `M' - 2C` is skew (Property 1) and the one Pinocchio's `computeCoriolisMatrix` returns;
//! * `M'` in `O(n^2)` from the twists' and the inertias' rates (see `mass_and_rate`), equal to
//!   `C + C^T` (tested).
//!
//! Reference: R. Featherstone, *Rigid Body Dynamics Algorithms*, Springer 2008, chapters 2 and 5.

use nalgebra::{Isometry3, Matrix3, Translation3, Unit, UnitQuaternion, Vector3, Vector6};

use super::spatial::{cross_force, cross_motion, skew, SpatialInertia};
use super::RobotModel;
use crate::{Matrix, Vector};

/// How a joint moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis by `q` \[rad\] (URDF `revolute` and `continuous`).
    Revolute,
    /// Translation along the axis by `q` \[m\].
    Prismatic,
}

/// One moving joint and the body it carries (fixed joints already merged).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Link {
    /// Joint type.
    pub kind: JointKind,
    /// Pose of the joint frame in the previous body's frame at `q = 0` (URDF `origin`).
    pub origin: Isometry3<f64>,
    /// Unit joint axis in the joint frame (URDF `axis`).
    pub axis: Unit<Vector3<f64>>,
    /// Mass of the body \[kg\], positive.
    pub mass: f64,
    /// Centre of mass in the body (child) frame \[m\].
    pub com: Vector3<f64>,
    /// Rotational inertia about the centre of mass, body-frame axes [kg m^2], positive definite.
    pub inertia: Matrix3<f64>,
}

impl Link {
    /// The joint's own motion at coordinate `q`: rotation about or translation along the axis.
    pub fn motion(&self, q: f64) -> Isometry3<f64> {
        match self.kind {
            JointKind::Revolute => Isometry3::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(&self.axis, q),
            ),
            JointKind::Prismatic => Isometry3::from_parts(
                Translation3::from(self.axis.into_inner() * q),
                UnitQuaternion::identity(),
            ),
        }
    }
}

/// `R I R^T` for a symmetric `I`, computing the six distinct entries only.
#[inline]
fn congruence(r: &Matrix3<f64>, i: &Matrix3<f64>) -> Matrix3<f64> {
    let a = r * i;
    let e =
        |p: usize, q: usize| a[(p, 0)] * r[(q, 0)] + a[(p, 1)] * r[(q, 1)] + a[(p, 2)] * r[(q, 2)];
    let (xx, xy, xz, yy, yz, zz) = (e(0, 0), e(0, 1), e(0, 2), e(1, 1), e(1, 2), e(2, 2));
    Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz)
}

/// A serial chain of `N` moving joints on a fixed base, with gravity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Chain<const N: usize> {
    links: [Link; N],
    /// The constant parts of each link, in the form the algorithms use.
    fixed: [Fixed; N],
    /// Gravity acceleration in the root frame [m/s^2].
    gravity: Vector3<f64>,
}

/// What never changes in a link, precomputed: origin as a rotation matrix and translation, the
/// axis with its cross-product matrix and its square (Rodrigues' formula), the body inertia.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Fixed {
    /// The origin's rotation.
    rot: OriginRotation,
    trans: Vector3<f64>,
    axis: Vector3<f64>,
    k: Matrix3<f64>,
    k2: Matrix3<f64>,
    /// `Some((c, sign))` when the axis is `sign` times coordinate axis `c` (most URDF joints):
    /// the joint rotation then touches two columns only.
    aligned: Option<(usize, f64)>,
}

/// The rotation of a joint origin, in the cheapest form that is exact to rounding.
#[derive(Debug, Clone, Copy, PartialEq)]
enum OriginRotation {
    Identity,
    /// About coordinate axis `c`, by an angle of this cosine and sine (URDF `rpy` with a single
    /// non-zero angle, as in every Denavit-Hartenberg chain).
    Axis {
        c: usize,
        cos: f64,
        sin: f64,
    },
    General(Matrix3<f64>),
}

impl OriginRotation {
    fn of(r: &Matrix3<f64>) -> Self {
        if *r == Matrix3::identity() {
            return OriginRotation::Identity;
        }
        for c in 0..3 {
            let (u, w) = ((c + 1) % 3, (c + 2) % 3);
            let planar = r[(c, c)] == 1.0
                && [r[(c, u)], r[(c, w)], r[(u, c)], r[(w, c)]] == [0.0; 4]
                && r[(w, w)] == r[(u, u)]
                && r[(u, w)] == -r[(w, u)];
            if planar {
                return OriginRotation::Axis {
                    c,
                    cos: r[(u, u)],
                    sin: r[(w, u)],
                };
            }
        }
        OriginRotation::General(*r)
    }
}

/// `rot * R(e_c, angle)` for a rotation about coordinate axis `c`: only the two other columns
/// change (6 products per column pair instead of a 27-product matrix multiplication).
#[inline]
fn rotate_about_axis(rot: &mut Matrix3<f64>, c: usize, cos: f64, sin: f64) {
    let (u, w) = ((c + 1) % 3, (c + 2) % 3);
    let (cu, cw) = (rot.column(u).into_owned(), rot.column(w).into_owned());
    rot.set_column(u, &(cu * cos + cw * sin));
    rot.set_column(w, &(cw * cos - cu * sin));
}

impl Fixed {
    fn of(l: &Link) -> Self {
        let axis = l.axis.into_inner();
        let k = skew(&axis);
        let rot = *l.origin.rotation.to_rotation_matrix().matrix();
        let aligned = (0..3).find_map(|c| {
            let others = (0..3).filter(|&o| o != c).all(|o| axis[o] == 0.0);
            (others && axis[c].abs() == 1.0).then_some((c, axis[c]))
        });
        Self {
            rot: OriginRotation::of(&rot),
            trans: l.origin.translation.vector,
            axis,
            k,
            k2: k * k,
            aligned,
        }
    }
}

/// Why a chain was refused.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ChainError {
    /// Link `index` (0-based, root to tip) has a mass that is not finite and positive.
    Mass {
        /// Index of the moving joint.
        index: usize,
    },
    /// Link `index` has a rotational inertia that is not symmetric positive definite.
    Inertia {
        /// Index of the moving joint.
        index: usize,
    },
    /// A pose, axis or centre of mass is not finite.
    NotFinite {
        /// Index of the moving joint.
        index: usize,
    },
}

impl core::fmt::Display for ChainError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ChainError::Mass { index } => write!(f, "body {index}: mass must be positive"),
            ChainError::Inertia { index } => {
                write!(
                    f,
                    "body {index}: inertia must be symmetric positive definite"
                )
            }
            ChainError::NotFinite { index } => write!(f, "joint {index}: values must be finite"),
        }
    }
}

impl core::error::Error for ChainError {}

/// Forward kinematics in the root frame: twists and body inertias.
struct Kinematics<const N: usize> {
    s: [Vector6<f64>; N],
    /// Centres of mass in the root frame.
    com: [Vector3<f64>; N],
    /// Body inertias in the root frame (left zero when not asked for).
    body: [SpatialInertia; N],
}

impl<const N: usize> Chain<N> {
    /// A chain from its links (root to tip) and the gravity vector in the root frame.
    pub fn new(links: [Link; N], gravity: Vector3<f64>) -> Result<Self, ChainError> {
        for (index, l) in links.iter().enumerate() {
            if !(l.mass.is_finite() && l.mass > 0.0) {
                return Err(ChainError::Mass { index });
            }
            let finite = l.origin.translation.vector.iter().all(|x| x.is_finite())
                && l.origin.rotation.coords.iter().all(|x| x.is_finite())
                && l.axis.iter().all(|x| x.is_finite())
                && l.com.iter().all(|x| x.is_finite());
            if !finite || !gravity.iter().all(|x| x.is_finite()) {
                return Err(ChainError::NotFinite { index });
            }
            let i = l.inertia;
            let asym = (i - i.transpose()).amax();
            if !i.iter().all(|x| x.is_finite()) || asym > 1e-12 * i.amax() || i.cholesky().is_none()
            {
                return Err(ChainError::Inertia { index });
            }
        }
        let fixed = core::array::from_fn(|i| Fixed::of(&links[i]));
        Ok(Self {
            links,
            fixed,
            gravity,
        })
    }

    /// The links, root to tip.
    pub fn links(&self) -> &[Link; N] {
        &self.links
    }

    /// Gravity in the root frame [m/s^2].
    pub fn gravity_vector(&self) -> Vector3<f64> {
        self.gravity
    }

    /// The same chain with another gravity vector.
    pub fn with_gravity(self, gravity: Vector3<f64>) -> Self {
        Self { gravity, ..self }
    }

    /// The same chain with the mass of the last body scaled by `factor` (a payload), its centre
    /// of mass and rotational inertia scaled alike.
    pub fn with_last_mass_scaled(mut self, factor: f64) -> Self {
        if let Some(l) = self.links.last_mut() {
            l.mass *= factor;
            l.inertia *= factor;
        }
        self
    }

    fn kinematics(&self, q: &Vector<N>) -> Kinematics<N> {
        self.kinematics_with(q, true)
    }

    fn kinematics_with(&self, q: &Vector<N>, inertias: bool) -> Kinematics<N> {
        let mut s = [Vector6::zeros(); N];
        let mut com = [Vector3::zeros(); N];
        let mut body = [SpatialInertia::ZERO; N];
        let (mut rot, mut pos) = (Matrix3::identity(), Vector3::zeros());
        for i in 0..N {
            let (l, f) = (&self.links[i], &self.fixed[i]);
            // The joint frame, then the joint's own motion.
            pos += rot * f.trans;
            match f.rot {
                OriginRotation::Identity => {}
                OriginRotation::Axis { c, cos, sin } => rotate_about_axis(&mut rot, c, cos, sin),
                OriginRotation::General(r) => rot *= r,
            }
            let a = match f.aligned {
                Some((c, sign)) => rot.column(c) * sign,
                None => rot * f.axis,
            };
            match l.kind {
                JointKind::Revolute => {
                    let v = pos.cross(&a);
                    s[i] = Vector6::new(a[0], a[1], a[2], v[0], v[1], v[2]);
                    let (sn, cs) = crate::sin_cos(q[i]);
                    match f.aligned {
                        Some((c, sign)) => rotate_about_axis(&mut rot, c, cs, sn * sign),
                        None => rot *= Matrix3::identity() + f.k * sn + f.k2 * (1.0 - cs),
                    }
                }
                JointKind::Prismatic => {
                    s[i] = Vector6::new(0.0, 0.0, 0.0, a[0], a[1], a[2]);
                    pos += a * q[i];
                }
            }
            com[i] = pos + rot * l.com;
            if inertias {
                body[i] = SpatialInertia::new(l.mass, &com[i], &congruence(&rot, &l.inertia));
            }
        }
        Kinematics { s, com, body }
    }

    /// Composite inertias `Ic_i = sum_{b >= i} I_b`.
    fn composite(k: &Kinematics<N>) -> [SpatialInertia; N] {
        let mut ic = k.body;
        for i in (0..N.saturating_sub(1)).rev() {
            let next = ic[i + 1];
            ic[i].accumulate(&next);
        }
        ic
    }

    /// Inverse dynamics (RNEA): `tau = M q'' + C q' + G`.
    pub fn rnea(&self, q: &Vector<N>, qd: &Vector<N>, qdd: &Vector<N>) -> Vector<N> {
        self.rnea_at(&self.kinematics(q), qd, qdd)
    }

    fn rnea_at(&self, k: &Kinematics<N>, qd: &Vector<N>, qdd: &Vector<N>) -> Vector<N> {
        let mut v = Vector6::zeros();
        let mut a = Vector6::new(
            0.0,
            0.0,
            0.0,
            -self.gravity[0],
            -self.gravity[1],
            -self.gravity[2],
        );
        let mut f = [Vector6::zeros(); N];
        for i in 0..N {
            v += k.s[i] * qd[i];
            a += k.s[i] * qdd[i] + cross_motion(&v, &k.s[i]) * qd[i];
            f[i] = k.body[i].mul(&a) + cross_force(&v, &k.body[i].mul(&v));
        }
        let mut tau = Vector::<N>::zeros();
        let mut total = Vector6::zeros();
        for i in (0..N).rev() {
            total += f[i];
            tau[i] = k.s[i].dot(&total);
        }
        tau
    }

    /// The mass matrix by the composite-rigid-body algorithm.
    pub fn crba(&self, q: &Vector<N>) -> Matrix<N> {
        Self::crba_at(&self.kinematics(q))
    }

    fn crba_at(k: &Kinematics<N>) -> Matrix<N> {
        let mut ic = k.body;
        for i in (0..N.saturating_sub(1)).rev() {
            let next = ic[i + 1];
            ic[i].accumulate(&next);
        }
        let mut m = Matrix::<N>::zeros();
        for j in 0..N {
            let f = ic[j].mul(&k.s[j]);
            for i in 0..=j {
                m[(i, j)] = k.s[i].dot(&f);
                m[(j, i)] = m[(i, j)];
            }
        }
        m
    }

    /// `M` and `M'` in `O(n^2)`: with `v_j` the twist of body `j`, `S_j' = v_j x S_j`, and the
    /// rate of each body inertia under its own motion (`m' = 0`, `h' = m (v_O + w x c)`,
    /// `ib' = [w] ic - ic [w] + m (2 c.c' 1 - c' c^T - c c'^T)`), summed into composite rates
    /// `Bc_j`: `M'_ij = S_i'.(Ic_j S_j) + S_i.(Bc_j S_j + Ic_j S_j')` for `i <= j`.
    fn mass_and_rate(&self, q: &Vector<N>, qd: &Vector<N>) -> (Matrix<N>, Matrix<N>) {
        let k = self.kinematics(q);
        let mut ic = k.body;
        let mut rate = [SpatialInertia::ZERO; N];
        let mut v = Vector6::zeros();
        let mut s_dot = [Vector6::zeros(); N];
        for b in 0..N {
            v += k.s[b] * qd[b];
            s_dot[b] = cross_motion(&v, &k.s[b]);
            let (w, v_o) = (
                v.fixed_rows::<3>(0).into_owned(),
                v.fixed_rows::<3>(3).into_owned(),
            );
            let (m, c) = (self.links[b].mass, k.com[b]);
            let c_dot = v_o + w.cross(&c);
            let i_c = ic[b].ib - (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * m;
            let wx = skew(&w);
            let ib_dot = wx * i_c - i_c * wx
                + (Matrix3::identity() * (2.0 * c.dot(&c_dot))
                    - c_dot * c.transpose()
                    - c * c_dot.transpose())
                    * m;
            rate[b] = SpatialInertia {
                m: 0.0,
                h: c_dot * m,
                ib: ib_dot,
            };
        }
        for j in (0..N.saturating_sub(1)).rev() {
            let (next, next_rate) = (ic[j + 1], rate[j + 1]);
            ic[j].accumulate(&next);
            rate[j].accumulate(&next_rate);
        }
        let mut m = Matrix::<N>::zeros();
        let mut m_dot = Matrix::<N>::zeros();
        for j in 0..N {
            let f = ic[j].mul(&k.s[j]);
            let g = rate[j].mul(&k.s[j]) + ic[j].mul(&s_dot[j]);
            for i in 0..=j {
                m[(i, j)] = k.s[i].dot(&f);
                m[(j, i)] = m[(i, j)];
                m_dot[(i, j)] = s_dot[i].dot(&f) + k.s[i].dot(&g);
                m_dot[(j, i)] = m_dot[(i, j)];
            }
        }
        (m, m_dot)
    }

    /// `dM/dq_k` for every `k`, from one forward-kinematics pass. With `x[k][i] = S_k x S_i` and
    /// `y[k][j] = Ic_k S_j`, and `m . (s x* f) = -(s x m) . f`:
    /// `dM_ij/dq_k = -x[k][i] . y[j][j]` for `i <= k < j`, and
    /// `-x[k][i] . y[k][j] - y[k][i] . x[k][j]` for `k >= j >= i`.
    fn mass_matrix_gradient(&self, k: &Kinematics<N>) -> [Matrix<N>; N] {
        let ic = Self::composite(k);
        let mut x = [[Vector6::zeros(); N]; N];
        let mut y = [[Vector6::zeros(); N]; N];
        for kk in 0..N {
            for i in 0..=kk {
                x[kk][i] = cross_motion(&k.s[kk], &k.s[i]);
                y[kk][i] = ic[kk].mul(&k.s[i]);
            }
        }
        let mut out = [Matrix::<N>::zeros(); N];
        for (kk, dm) in out.iter_mut().enumerate() {
            for j in 0..N {
                for i in 0..=j.min(kk) {
                    let value = if kk < j {
                        -x[kk][i].dot(&y[j][j])
                    } else {
                        -x[kk][i].dot(&y[kk][j]) - y[kk][i].dot(&x[kk][j])
                    };
                    dm[(i, j)] = value;
                    dm[(j, i)] = value;
                }
            }
        }
        out
    }

    /// The Coriolis matrix from the Christoffel symbols (see the module doc).
    pub fn coriolis(&self, q: &Vector<N>, qd: &Vector<N>) -> Matrix<N> {
        let k = self.kinematics(q);
        let dm = self.mass_matrix_gradient(&k);
        let mut m_dot = Matrix::<N>::zeros();
        for (kk, d) in dm.iter().enumerate() {
            m_dot += d * qd[kk];
        }
        // C_ij = 1/2 (M'_ij + sum_k (dM_ik/dq_j - dM_jk/dq_i) q'_k)
        Matrix::<N>::from_fn(|i, j| {
            let mut c = m_dot[(i, j)];
            for kk in 0..N {
                c += (dm[j][(i, kk)] - dm[i][(j, kk)]) * qd[kk];
            }
            0.5 * c
        })
    }

    /// Potential energy `V(q) = -sum_b m_b g . c_b(q)` \[J\], zero at the root origin; `G = dV/dq`.
    pub fn potential_energy(&self, q: &Vector<N>) -> f64 {
        // Deliberately through isometries and `Link::motion`, not the fast kinematics: the test
        // `G = dV/dq` then checks one forward kinematics against another.
        let mut pose = Isometry3::identity();
        let mut v = 0.0;
        for (i, l) in self.links.iter().enumerate() {
            pose = pose * l.origin * l.motion(q[i]);
            let c = pose * nalgebra::Point3::from(l.com);
            v -= l.mass * self.gravity.dot(&c.coords);
        }
        v
    }

    /// Gravity torque `G(q) = -S_i . sum_{b >= i} (c_b x m_b g, m_b g)`: RNEA at rest, which
    /// needs only masses and centres of mass.
    pub fn gravity_torque(&self, q: &Vector<N>) -> Vector<N> {
        let k = self.kinematics_with(q, false);
        let mut tau = Vector::<N>::zeros();
        let mut w = Vector6::zeros();
        for i in (0..N).rev() {
            let f = self.gravity * self.links[i].mass;
            let n = k.com[i].cross(&f);
            w += Vector6::new(n[0], n[1], n[2], f[0], f[1], f[2]);
            tau[i] = -k.s[i].dot(&w);
        }
        tau
    }
}

impl<const N: usize> RobotModel<N> for Chain<N> {
    fn mass_matrix(&self, q: &Vector<N>) -> Matrix<N> {
        self.crba(q)
    }

    fn mass_matrix_dot(&self, q: &Vector<N>, qd: &Vector<N>) -> Matrix<N> {
        self.mass_and_mass_dot(q, qd).1
    }

    fn mass_and_mass_dot(&self, q: &Vector<N>, qd: &Vector<N>) -> (Matrix<N>, Matrix<N>) {
        self.mass_and_rate(q, qd)
    }

    fn coriolis_matrix(&self, q: &Vector<N>, qd: &Vector<N>) -> Matrix<N> {
        self.coriolis(q, qd)
    }

    fn gravity(&self, q: &Vector<N>) -> Vector<N> {
        self.gravity_torque(q)
    }

    fn bias(&self, q: &Vector<N>, qd: &Vector<N>) -> Vector<N> {
        self.rnea(q, qd, &Vector::zeros())
    }

    fn mass_and_bias(&self, q: &Vector<N>, qd: &Vector<N>) -> (Matrix<N>, Vector<N>) {
        let k = self.kinematics(q);
        (Self::crba_at(&k), self.rnea_at(&k, qd, &Vector::zeros()))
    }

    fn h(&self, q: &Vector<N>, qd: &Vector<N>) -> Vector<N> {
        // H = -M' q' + (C q' + G): M' in O(n^2), the bias by RNEA; no O(n^3) Coriolis matrix.
        self.bias(q, qd) - self.mass_and_rate(q, qd).1 * qd
    }
}
