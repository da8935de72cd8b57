//! Rigid-body dynamics of a serial chain of revolute and prismatic joints (fixed base), for arms
//! loaded from URDF. Kinematics (twists, velocities, gravity) are in the root frame; the
//! CRBA carries composite inertias in each body's own frame, where a body's inertia is constant.
//! Every buffer is on the stack.
//!
//! For each joint `i` (root to tip) the world-frame unit twist `S_i` and, for each body, the
//! world-frame spatial inertia `I_b` follow from forward kinematics. Then, with the composite
//! inertia `Ic_i = sum_{b >= i} I_b`:
//!
//! * `M_ij = S_i^T Ic_max(i,j) S_j` (composite-rigid-body algorithm, CRBA). [`Chain::crba`]
//!   sums the composite inertias in the bodies' own frames instead (see there); the tick's `M`
//!   reuses the root-frame body inertias it has already;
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
//! **One pass per tick** ([`RobotModel::update`]): forward kinematics, the body twists
//! `v_i = v_{i-1} + S_i q'_i` and `S_i' = v_i x S_i`, then only what is asked for. In `O(n)`,
//! with the composite momenta `h_i = sum_{b >= i} I_b v_b`:
//!
//! * `F_i = (M q')_i = S_i . h_i`;
//! * `H_i = G_i - S_i' . h_i` (because `M' q' = C q' + S'^T h`), which is also `beta = G - C^T q'`;
//! * controller (23)'s `M a + C(q, q') v + G` ([`RobotModel::passivity_torque`]): with
//!   `V_b = sum_{j <= b} S_j v_j` and `A_b = a_0 + sum_{j <= b} (S_j a_j + S_j' v_j)`,
//!   `f_b = I_b A_b + 1/2 (v_b x* I_b V_b - I_b (v_b x V_b) + V_b x* I_b v_b)`,
//!   `tau_i = S_i . sum_{b >= i} f_b`. The symmetric split of the inertia rate
//!   `I_b' = v_b x* I_b - I_b v_b x` (plus the skew term in `I_b v_b`) is the one whose `C` is the
//!   Christoffel matrix (Echeandia and Wensing, 2021); tested against the matrix;
//! * controller (15)'s `M a + M' u` ([`RobotModel::inertia_torque`]): with `V_b`, `A_b` as above
//!   (no gravity) for `u`, `f_b = I_b A_b + v_b x* I_b V_b - I_b (v_b x V_b)` and
//!   `tau_i = S_i . sum_{b >= i} f_b + S_i' . sum_{b >= i} I_b V_b`.
//!
//! Reference: R. Featherstone, *Rigid Body Dynamics Algorithms*, Springer 2008, chapters 2 and 5.

use nalgebra::{
    Isometry3, Matrix3, Quaternion, Translation3, Unit, UnitQuaternion, Vector3, Vector6,
};

use super::spatial::{cross_force, cross_motion, mat_vec, skew, SpatialInertia};
use super::{Data, Needs, RobotModel};
use crate::{Matrix, Real, Vector};

/// How a joint moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the axis by `q` \[rad\] (URDF `revolute` and `continuous`).
    Revolute,
    /// Translation along the axis by `q` \[m\].
    Prismatic,
}

/// One moving joint and the body it carries (fixed joints already merged).
#[derive(Debug, Clone, Copy)]
pub struct Link<T = f64> {
    /// Joint type.
    pub kind: JointKind,
    /// Pose of the joint frame in the previous body's frame at `q = 0` (URDF `origin`).
    pub origin: Isometry3<T>,
    /// Unit joint axis in the joint frame (URDF `axis`).
    pub axis: Unit<Vector3<T>>,
    /// Mass of the body \[kg\], positive.
    pub mass: T,
    /// Centre of mass in the body (child) frame \[m\].
    pub com: Vector3<T>,
    /// Rotational inertia about the centre of mass, body-frame axes [kg m^2], positive definite.
    pub inertia: Matrix3<T>,
}

impl<T: Real> PartialEq for Link<T> {
    fn eq(&self, o: &Self) -> bool {
        self.kind == o.kind
            && self.origin == o.origin
            && self.axis == o.axis
            && self.mass == o.mass
            && self.com == o.com
            && self.inertia == o.inertia
    }
}

impl<T: Real> Link<T> {
    /// The joint's own motion at coordinate `q`: rotation about or translation along the axis.
    pub fn motion(&self, q: T) -> Isometry3<T> {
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

    /// The same link in another scalar.
    pub fn cast<U: Real>(&self) -> Link<U> {
        let c = |x: T| U::of(x.to_f64());
        let quat = self.origin.rotation.coords.map(c);
        Link {
            kind: self.kind,
            origin: Isometry3::from_parts(
                Translation3::from(self.origin.translation.vector.map(c)),
                UnitQuaternion::from_quaternion(Quaternion::from(quat)),
            ),
            axis: Unit::new_normalize(self.axis.into_inner().map(c)),
            mass: c(self.mass),
            com: self.com.map(c),
            inertia: self.inertia.map(c),
        }
    }
}

/// `R I R^T` for a symmetric `I`, computing the six distinct entries only.
#[inline]
fn congruence<T: Real>(r: &Matrix3<T>, i: &Matrix3<T>) -> Matrix3<T> {
    // a = r i, row by row: a[p] = i r[p] (i symmetric).
    let row = |p: usize| mat_vec(i, &Vector3::new(r[(p, 0)], r[(p, 1)], r[(p, 2)]));
    let (a0, a1, a2) = (row(0), row(1), row(2));
    let a = Matrix3::new(
        a0[0], a0[1], a0[2], a1[0], a1[1], a1[2], a2[0], a2[1], a2[2],
    );
    let e =
        |p: usize, q: usize| a[(p, 0)] * r[(q, 0)] + a[(p, 1)] * r[(q, 1)] + a[(p, 2)] * r[(q, 2)];
    let (xx, xy, xz, yy, yz, zz) = (e(0, 0), e(0, 1), e(0, 2), e(1, 1), e(1, 2), e(2, 2));
    Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz)
}

/// A spatial inertia given in a frame's axes, in the axes of its parent frame rotated from it by
/// `R`: `R ib R^T`, `R h`.
#[inline(always)]
fn rotate_inertia<T: Real>(ic: &mut SpatialInertia<T>, r: &Matrix3<T>) {
    ic.ib = congruence(r, &ic.ib);
    ic.h = mat_vec(r, &ic.h);
}

/// A plane rotation's angle, with the products that rotating a symmetric matrix by it uses.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Planar<T> {
    cos: T,
    sin: T,
    /// `sin^2`, `cos sin`, `2 cos sin` and `cos^2 - sin^2`.
    ss: T,
    cs: T,
    cs2: T,
    c2: T,
}

impl<T: Real> Planar<T> {
    #[inline(always)]
    fn new(cos: T, sin: T) -> Self {
        let (ss, cs) = (sin * sin, cos * sin);
        Self {
            cos,
            sin,
            ss,
            cs,
            cs2: cs + cs,
            c2: cos * cos - ss,
        }
    }
}

/// [`rotate_inertia`] for `R` the rotation about coordinate axis `c` by `angle`: only row and
/// column `c` (a plane rotation) and the other 2x2 block change.
#[inline(always)]
fn rotate_inertia_about_axis<T: Real>(ic: &mut SpatialInertia<T>, c: usize, angle: &Planar<T>) {
    match c {
        0 => rotate_inertia_planar::<T, 0, 1, 2>(ic, angle),
        1 => rotate_inertia_planar::<T, 1, 2, 0>(ic, angle),
        _ => rotate_inertia_planar::<T, 2, 0, 1>(ic, angle),
    }
}

#[inline(always)]
fn rotate_inertia_planar<T: Real, const C: usize, const U: usize, const W: usize>(
    ic: &mut SpatialInertia<T>,
    p: &Planar<T>,
) {
    let ib = &mut ic.ib;
    let (cu, cw) = (ib[(C, U)], ib[(C, W)]);
    let (cu, cw) = (p.cos * cu - p.sin * cw, p.sin * cu + p.cos * cw);
    // [[a, b], [b, d]] -> R [[a, b], [b, d]] R^T: a - y, d + y with
    // y = a - (c^2 a - 2 c s b + s^2 d) = s^2 (a - d) + 2 c s b, and c s (a - d) + (c^2 - s^2) b.
    let (a, b, d) = (ib[(U, U)], ib[(U, W)], ib[(W, W)]);
    let diff = a - d;
    let y = diff * p.ss + b * p.cs2;
    let b = diff * p.cs + b * p.c2;
    ib[(U, U)] = a - y;
    ib[(W, W)] = d + y;
    ib[(U, W)] = b;
    ib[(W, U)] = b;
    ib[(C, U)] = cu;
    ib[(U, C)] = cu;
    ib[(C, W)] = cw;
    ib[(W, C)] = cw;
    let (hu, hw) = (ic.h[U], ic.h[W]);
    ic.h[U] = p.cos * hu - p.sin * hw;
    ic.h[W] = p.sin * hu + p.cos * hw;
}

/// A spatial inertia about a frame's origin, about the origin of a parent frame with the same
/// axes in which that origin sits at `p`: with `h' = h + m p`,
/// `ib' = ib + 2 (p.h) 1 - (h p^T + p h^T) + m (|p|^2 1 - p p^T)`
/// `= ib + p.(h + h') 1 - (h' p^T + p h^T)`.
#[inline(always)]
fn shift_inertia<T: Real>(ic: &mut SpatialInertia<T>, p: &Vector3<T>) {
    let h = ic.h;
    let h2 = h + p * ic.m;
    let t = p.dot(&(h + h2));
    let ib = &mut ic.ib;
    let e = |k: usize, l: usize| h2[k] * p[l] + p[k] * h[l];
    let (xy, xz, yz) = (
        ib[(0, 1)] - e(0, 1),
        ib[(0, 2)] - e(0, 2),
        ib[(1, 2)] - e(1, 2),
    );
    ib[(0, 0)] += t - e(0, 0);
    ib[(1, 1)] += t - e(1, 1);
    ib[(2, 2)] += t - e(2, 2);
    (ib[(0, 1)], ib[(1, 0)]) = (xy, xy);
    (ib[(0, 2)], ib[(2, 0)]) = (xz, xz);
    (ib[(1, 2)], ib[(2, 1)]) = (yz, yz);
    ic.h = h2;
}

/// [`shift_inertia`] for `p = d e_c`: only the two other diagonal entries and row `c` change.
#[inline(always)]
fn shift_inertia_along_axis<T: Real>(ic: &mut SpatialInertia<T>, c: usize, d: T) {
    match c {
        0 => shift_inertia_axis::<T, 0, 1, 2>(ic, d),
        1 => shift_inertia_axis::<T, 1, 2, 0>(ic, d),
        _ => shift_inertia_axis::<T, 2, 0, 1>(ic, d),
    }
}

#[inline(always)]
fn shift_inertia_axis<T: Real, const C: usize, const U: usize, const W: usize>(
    ic: &mut SpatialInertia<T>,
    d: T,
) {
    let h = ic.h;
    // (The composite mass is known early: m d and m d^2 wait for nothing.)
    let md = ic.m * d;
    let hc = h[C] + md;
    let t = (h[C] + h[C]) * d + md * d;
    ic.ib[(U, U)] += t;
    ic.ib[(W, W)] += t;
    let (cu, cw) = (ic.ib[(C, U)] - d * h[U], ic.ib[(C, W)] - d * h[W]);
    ic.ib[(C, U)] = cu;
    ic.ib[(U, C)] = cu;
    ic.ib[(C, W)] = cw;
    ic.ib[(W, C)] = cw;
    ic.h[C] = hc;
}

/// A serial chain of `N` moving joints on a fixed base, with gravity.
#[derive(Debug, Clone, Copy)]
pub struct Chain<const N: usize, T = f64> {
    links: [Link<T>; N],
    /// The constant parts of each link, in the form the algorithms use.
    fixed: [Fixed<T>; N],
    /// Gravity acceleration in the root frame [m/s^2].
    gravity: Vector3<T>,
}

/// What never changes in a link, precomputed: origin as a rotation matrix and translation, the
/// axis with its cross-product matrix and its square (Rodrigues' formula), the body inertia.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Fixed<T> {
    /// The origin's rotation.
    rot: OriginRotation<T>,
    /// The origin's translation, in the parent's frame.
    trans: Offset<T>,
    axis: Vector3<T>,
    k: Matrix3<T>,
    k2: Matrix3<T>,
    /// `Some((c, sign))` when the axis is `sign` times coordinate axis `c` (most URDF joints):
    /// the joint rotation then touches two columns only.
    aligned: Option<(usize, T)>,
    /// The body's spatial inertia about its own frame's origin, in its own axes.
    body: SpatialInertia<T>,
}

/// The translation of a joint origin, in the cheapest exact form: most URDF origins (and every
/// Denavit-Hartenberg one) move along one axis of the parent's frame, or not at all.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Offset<T> {
    Zero,
    /// Along coordinate axis `c`, by this distance.
    Axis(usize, T),
    General(Vector3<T>),
}

impl<T: Real> Offset<T> {
    fn of(p: &Vector3<T>) -> Self {
        let nonzero: usize = p.iter().filter(|x| **x != T::zero()).count();
        match nonzero {
            0 => Offset::Zero,
            1 => {
                let c = (0..3).find(|&c| p[c] != T::zero()).unwrap_or(0);
                Offset::Axis(c, p[c])
            }
            _ => Offset::General(*p),
        }
    }

    /// `rot * p`.
    #[inline(always)]
    fn rotated(&self, rot: &Matrix3<T>) -> Vector3<T> {
        match *self {
            Offset::Zero => Vector3::zeros(),
            Offset::Axis(c, d) => signed_column(rot, c, d),
            Offset::General(p) => mat_vec(rot, &p),
        }
    }
}

/// The rotation of a joint origin, in the cheapest form that is exact to rounding.
#[derive(Debug, Clone, Copy, PartialEq)]
enum OriginRotation<T> {
    Identity,
    /// About coordinate axis `c`, by a constant angle (URDF `rpy` with a single non-zero angle,
    /// as in every Denavit-Hartenberg chain).
    Axis {
        c: usize,
        angle: Planar<T>,
    },
    General(Matrix3<T>),
}

impl<T: Real> OriginRotation<T> {
    fn of(r: &Matrix3<T>) -> Self {
        if *r == Matrix3::identity() {
            return OriginRotation::Identity;
        }
        let zero = T::zero();
        for c in 0..3 {
            let (u, w) = ((c + 1) % 3, (c + 2) % 3);
            let planar = r[(c, c)] == T::one()
                && [r[(c, u)], r[(c, w)], r[(u, c)], r[(w, c)]] == [zero; 4]
                && r[(w, w)] == r[(u, u)]
                && r[(u, w)] == -r[(w, u)];
            if planar {
                return OriginRotation::Axis {
                    c,
                    angle: Planar::new(r[(u, u)], r[(w, u)]),
                };
            }
        }
        OriginRotation::General(*r)
    }
}

/// `rot * R(e_c, angle)` for a rotation about coordinate axis `c`: only the two other columns
/// change (6 products per column pair instead of a 27-product matrix multiplication). Each axis
/// has its own straight-line code (the column indices are constants).
#[inline(always)]
fn rotate_about_axis<T: Real>(rot: &mut Matrix3<T>, c: usize, cos: T, sin: T) {
    match c {
        0 => rotate_columns::<T, 1, 2>(rot, cos, sin),
        1 => rotate_columns::<T, 2, 0>(rot, cos, sin),
        _ => rotate_columns::<T, 0, 1>(rot, cos, sin),
    }
}

#[inline(always)]
fn rotate_columns<T: Real, const U: usize, const W: usize>(rot: &mut Matrix3<T>, cos: T, sin: T) {
    for r in 0..3 {
        let (u, w) = (rot[(r, U)], rot[(r, W)]);
        rot[(r, U)] = u * cos + w * sin;
        rot[(r, W)] = w * cos - u * sin;
    }
}

/// Column `c` of `rot`, times `sign` (or any factor).
#[inline(always)]
fn signed_column<T: Real>(rot: &Matrix3<T>, c: usize, sign: T) -> Vector3<T> {
    match c {
        0 => Vector3::new(rot[(0, 0)], rot[(1, 0)], rot[(2, 0)]) * sign,
        1 => Vector3::new(rot[(0, 1)], rot[(1, 1)], rot[(2, 1)]) * sign,
        _ => Vector3::new(rot[(0, 2)], rot[(1, 2)], rot[(2, 2)]) * sign,
    }
}

impl<T: Real> Fixed<T> {
    fn of(l: &Link<T>) -> Self {
        let axis = l.axis.into_inner();
        let k = skew(&axis);
        let rot = *l.origin.rotation.to_rotation_matrix().matrix();
        let aligned = (0..3).find_map(|c| {
            let others = (0..3).filter(|&o| o != c).all(|o| axis[o] == T::zero());
            (others && axis[c].abs() == T::one()).then_some((c, axis[c]))
        });
        Self {
            rot: OriginRotation::of(&rot),
            trans: Offset::of(&l.origin.translation.vector),
            axis,
            k,
            k2: k * k,
            aligned,
            body: SpatialInertia::new(l.mass, &l.com, &l.inertia),
        }
    }
}

/// Whether the symmetric 3x3 `i` is positive semidefinite: every principal minor is
/// non-negative, up to rounding at the scale of `i`.
fn positive_semidefinite<T: Real>(i: &Matrix3<T>) -> bool {
    let s = i.amax();
    let tol = T::default_epsilon() * T::of(1e4); // 2e-12 in f64, 1e-3 in f32
    let minor = |a: usize, b: usize| i[(a, a)] * i[(b, b)] - i[(a, b)] * i[(b, a)];
    (0..3).all(|k| i[(k, k)] >= -tol * s)
        && [(0, 1), (0, 2), (1, 2)]
            .iter()
            .all(|&(a, b)| minor(a, b) >= -tol * s * s)
        && i.determinant() >= -tol * s * s * s
}

/// The first pivot at which the Cholesky factorization of `m` meets a non-positive (or, at the
/// scale of `m`'s diagonal, vanishing) value: the joint whose row makes `m` singular.
fn first_singular_pivot<T: Real, const N: usize>(m: &Matrix<N, T>) -> Option<usize> {
    let scale = (0..N)
        .map(|i| m[(i, i)].abs())
        .fold(T::zero(), |a, b| if b > a { b } else { a });
    let tol = T::default_epsilon() * T::of(16.0) * scale;
    let mut l = Matrix::<N, T>::zeros();
    for j in 0..N {
        let mut d = m[(j, j)];
        for k in 0..j {
            d -= l[(j, k)] * l[(j, k)];
        }
        // (NaN fails too.)
        if d.partial_cmp(&tol) != Some(core::cmp::Ordering::Greater) {
            return Some(j);
        }
        let d = d.sqrt();
        l[(j, j)] = d;
        for i in j + 1..N {
            let mut x = m[(i, j)];
            for k in 0..j {
                x -= l[(i, k)] * l[(j, k)];
            }
            l[(i, j)] = x / d;
        }
    }
    None
}

/// Why a chain was refused.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ChainError {
    /// Link `index` (0-based, root to tip) has a mass that is negative or not finite.
    Mass {
        /// Index of the moving joint.
        index: usize,
    },
    /// Link `index` has a rotational inertia that is not symmetric positive semidefinite.
    Inertia {
        /// Index of the moving joint.
        index: usize,
    },
    /// A pose, axis or centre of mass is not finite.
    NotFinite {
        /// Index of the moving joint.
        index: usize,
    },
    /// `M(q)` is singular: joint `index` moves no mass or inertia that its motion acts on (a
    /// massless last link, say). Massless links are accepted wherever `M(q)` stays positive
    /// definite.
    Singular {
        /// Index of the moving joint.
        index: usize,
    },
}

impl ChainError {
    /// The moving joint (0-based, root to tip) whose body or motion is at fault.
    pub fn index(&self) -> usize {
        match *self {
            ChainError::Mass { index }
            | ChainError::Inertia { index }
            | ChainError::NotFinite { index }
            | ChainError::Singular { index } => index,
        }
    }

    /// What is wrong, without the index (for messages that name the joint themselves).
    pub fn reason(&self) -> &'static str {
        match self {
            ChainError::Mass { .. } => "the mass of its body must be finite and not negative",
            ChainError::Inertia { .. } => {
                "the rotational inertia of its body must be symmetric positive semidefinite"
            }
            ChainError::NotFinite { .. } => "its pose, axis and centre of mass must be finite",
            ChainError::Singular { .. } => {
                "the mass matrix M(q) is singular: the bodies this joint moves have no mass or \
                 inertia that its motion acts on"
            }
        }
    }
}

impl core::fmt::Display for ChainError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "joint {}: {}", self.index(), self.reason())
    }
}

impl core::error::Error for ChainError {}

/// One tick's kinematics of a chain, in the root frame: what [`Chain`]'s tick-level functions
/// reuse (a field of the loop's [`Data`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainKinematics<const N: usize, T = f64> {
    /// Unit joint twists `S_i`.
    s: [Vector6<T>; N],
    /// Their rates `S_i' = v_i x S_i`.
    s_dot: [Vector6<T>; N],
    /// Body twists `v_i`.
    v: [Vector6<T>; N],
    /// Centres of mass.
    com: [Vector3<T>; N],
    /// Body spatial inertias.
    body: [SpatialInertia<T>; N],
    /// Composite momenta `h_i = sum_{b >= i} I_b v_b` (filled when `F`, `H` or `beta` is asked).
    hc: [Vector6<T>; N],
}

impl<T: Real, const N: usize> ChainKinematics<N, T> {
    fn zeros() -> Self {
        Self {
            s: [Vector6::zeros(); N],
            s_dot: [Vector6::zeros(); N],
            v: [Vector6::zeros(); N],
            com: [Vector3::zeros(); N],
            body: [SpatialInertia::zero(); N],
            hc: [Vector6::zeros(); N],
        }
    }
}

impl<T: Real, const N: usize> PartialEq for Chain<N, T> {
    fn eq(&self, o: &Self) -> bool {
        self.links == o.links && self.gravity == o.gravity
    }
}

impl<T: Real, const N: usize> Chain<N, T> {
    /// A chain from its links (root to tip) and the gravity vector in the root frame.
    pub fn new(links: [Link<T>; N], gravity: Vector3<T>) -> Result<Self, ChainError> {
        for (index, l) in links.iter().enumerate() {
            if !(l.mass.is_finite() && l.mass >= T::zero()) {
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
            if !i.iter().all(|x| x.is_finite())
                || asym > T::of(1e-12) * i.amax()
                || !positive_semidefinite(&i)
            {
                return Err(ChainError::Inertia { index });
            }
        }
        let fixed = core::array::from_fn(|i| Fixed::of(&links[i]));
        let chain = Self {
            links,
            fixed,
            gravity,
        };
        // Massless or flat bodies are fine as long as every joint still moves something: M(q)
        // must be positive definite. Checked at the zero pose and at two generic ones (a
        // singularity that only some poses have would need a pathological arm).
        for pose in 0..3 {
            let q = Vector::<N, T>::from_fn(|i, _| match pose {
                0 => T::zero(),
                1 => T::of(0.3 + 0.7 * i as f64),
                _ => T::of(-1.1 + 0.45 * i as f64),
            });
            if let Some(index) = first_singular_pivot(&chain.crba(&q)) {
                return Err(ChainError::Singular { index });
            }
        }
        Ok(chain)
    }

    /// The links, root to tip.
    pub fn links(&self) -> &[Link<T>; N] {
        &self.links
    }

    /// Gravity in the root frame [m/s^2].
    pub fn gravity_vector(&self) -> Vector3<T> {
        self.gravity
    }

    /// The same chain with another gravity vector.
    pub fn with_gravity(self, gravity: Vector3<T>) -> Self {
        Self { gravity, ..self }
    }

    /// The same chain with the mass of the last body scaled by `factor` (a payload), its centre
    /// of mass and rotational inertia scaled alike.
    pub fn with_last_mass_scaled(mut self, factor: T) -> Self {
        if let (Some(l), Some(f)) = (self.links.last_mut(), self.fixed.last_mut()) {
            l.mass *= factor;
            l.inertia *= factor;
            // The precomputed body inertia follows the link.
            *f = Fixed::of(l);
        }
        self
    }

    /// The same chain in another scalar (an `f32` controller's model of an `f64` description).
    pub fn cast<U: Real>(&self) -> Result<Chain<N, U>, ChainError> {
        let links = core::array::from_fn(|i| self.links[i].cast::<U>());
        Chain::new(links, self.gravity.map(|x| U::of(x.to_f64())))
    }

    /// Forward kinematics into `k`: twists, centres of mass and (if `inertias`) body inertias.
    fn kinematics_into(&self, k: &mut ChainKinematics<N, T>, q: &Vector<N, T>, inertias: bool) {
        self.walk(q, &Self::sincos(q), |i, s, com, rot, _| {
            k.s[i] = *s;
            k.com[i] = *com;
            if inertias {
                k.body[i] = self.body_inertia(i, com, rot);
            }
        });
    }

    /// Body `i`'s spatial inertia in the root frame, from its centre of mass and rotation there.
    #[inline(always)]
    fn body_inertia(&self, i: usize, com: &Vector3<T>, rot: &Matrix3<T>) -> SpatialInertia<T> {
        let l = &self.links[i];
        SpatialInertia::new(l.mass, com, &congruence(rot, &l.inertia))
    }

    /// Every joint's `(sin q_i, cos q_i)`. Computed together before a walk, the calls overlap
    /// (inside the walk they wait behind its products).
    #[inline(always)]
    fn sincos(q: &Vector<N, T>) -> [(T, T); N] {
        core::array::from_fn(|i| q[i].sincos())
    }

    /// Forward kinematics, root to tip: calls `visit(i, S_i, c_i, R_i, p_i)` with body `i`'s
    /// unit joint twist, centre of mass, rotation and origin in the root frame.
    #[inline(always)]
    fn walk(
        &self,
        q: &Vector<N, T>,
        sincos: &[(T, T); N],
        mut visit: impl FnMut(usize, &Vector6<T>, &Vector3<T>, &Matrix3<T>, &Vector3<T>),
    ) {
        let (mut rot, mut pos) = (Matrix3::<T>::identity(), Vector3::<T>::zeros());
        for i in 0..N {
            let (l, f) = (&self.links[i], &self.fixed[i]);
            // The joint frame, then the joint's own motion.
            pos += f.trans.rotated(&rot);
            match f.rot {
                OriginRotation::Identity => {}
                OriginRotation::Axis { c, angle } => {
                    rotate_about_axis(&mut rot, c, angle.cos, angle.sin)
                }
                OriginRotation::General(r) => rot *= r,
            }
            let a = match f.aligned {
                Some((c, sign)) => signed_column(&rot, c, sign),
                None => mat_vec(&rot, &f.axis),
            };
            let s = match l.kind {
                JointKind::Revolute => {
                    let v = pos.cross(&a);
                    let (sn, cs) = sincos[i];
                    match f.aligned {
                        Some((c, sign)) => rotate_about_axis(&mut rot, c, cs, sn * sign),
                        None => rot *= Matrix3::identity() + f.k * sn + f.k2 * (T::one() - cs),
                    }
                    Vector6::new(a[0], a[1], a[2], v[0], v[1], v[2])
                }
                JointKind::Prismatic => {
                    let z = T::zero();
                    pos += a * q[i];
                    Vector6::new(z, z, z, a[0], a[1], a[2])
                }
            };
            let com = pos + mat_vec(&rot, &l.com);
            visit(i, &s, &com, &rot, &pos);
        }
    }

    fn kinematics(&self, q: &Vector<N, T>) -> ChainKinematics<N, T> {
        let mut k = ChainKinematics::zeros();
        self.kinematics_into(&mut k, q, true);
        k
    }

    /// Body twists `v_i` and `S_i' = v_i x S_i` into `k`.
    fn velocities_into(k: &mut ChainKinematics<N, T>, qd: &Vector<N, T>) {
        let mut v = Vector6::zeros();
        for i in 0..N {
            v += k.s[i] * qd[i];
            k.v[i] = v;
            k.s_dot[i] = cross_motion(&v, &k.s[i]);
        }
    }

    /// The linear part of the base acceleration that stands for gravity, `a_0 = (0, -g)`.
    fn base_acceleration(&self) -> Vector6<T> {
        let (z, g) = (T::zero(), self.gravity);
        Vector6::new(z, z, z, -g[0], -g[1], -g[2])
    }

    /// Inverse dynamics (RNEA): `tau = M q'' + C q' + G`.
    pub fn rnea(&self, q: &Vector<N, T>, qd: &Vector<N, T>, qdd: &Vector<N, T>) -> Vector<N, T> {
        let (s, body) = self.twists_and_inertias(q);
        self.rnea_from(&s, &body, qd, qdd)
    }

    fn rnea_at(
        &self,
        k: &ChainKinematics<N, T>,
        qd: &Vector<N, T>,
        qdd: &Vector<N, T>,
    ) -> Vector<N, T> {
        self.rnea_from(&k.s, &k.body, qd, qdd)
    }

    /// RNEA from the twists and body inertias.
    fn rnea_from(
        &self,
        s: &[Vector6<T>; N],
        body: &[SpatialInertia<T>; N],
        qd: &Vector<N, T>,
        qdd: &Vector<N, T>,
    ) -> Vector<N, T> {
        let mut v = Vector6::zeros();
        let mut a = self.base_acceleration();
        let mut f = [Vector6::zeros(); N];
        for i in 0..N {
            v += s[i] * qd[i];
            a += s[i] * qdd[i] + cross_motion(&v, &s[i]) * qd[i];
            f[i] = body[i].mul(&a) + cross_force(&v, &body[i].mul(&v));
        }
        let mut tau = Vector::<N, T>::zeros();
        let mut total = Vector6::zeros();
        for i in (0..N).rev() {
            total += f[i];
            tau[i] = s[i].dot(&total);
        }
        tau
    }

    /// The unit joint twists and body inertias in the root frame, and nothing else (RNEA needs
    /// no more, and skips filling a whole [`ChainKinematics`]).
    fn twists_and_inertias(&self, q: &Vector<N, T>) -> ([Vector6<T>; N], [SpatialInertia<T>; N]) {
        let mut s = [Vector6::zeros(); N];
        let mut body = [SpatialInertia::zero(); N];
        self.walk(q, &Self::sincos(q), |i, si, com, rot, _| {
            s[i] = *si;
            body[i] = self.body_inertia(i, com, rot);
        });
        (s, body)
    }

    /// The mass matrix by the composite-rigid-body algorithm, `M_ij = S_i . (Ic_j S_j)` for
    /// `i <= j`, with the composite inertias summed in the bodies' own frames.
    ///
    /// `Ic_j` is carried in body `j`'s frame, where body `j`'s inertia `I_j` is a constant:
    /// `Ic_{j-1} = I_{j-1} + X_j Ic_j`, with `X_j` joint `j`'s motion and origin (tip to root).
    /// For the usual URDF joint (an axis and an origin rotation along coordinate axes, an origin
    /// offset along one) each step is two plane rotations and a one-axis shift, cheaper than
    /// turning every body inertia into the root frame (`R I R^T`). In body `j`'s frame `S_j` is
    /// the axis, so `Ic_j S_j` is a column of `Ic_j` and `M_jj` one of its entries; turned into
    /// the root frame with body `j`'s pose, `Ic_j S_j` is dotted with `S_0 .. S_{j-1}`.
    ///
    /// The forward walk (twists and poses, root to tip) and the composite inertias (tip to root,
    /// needing only the joints' sines and cosines) run in one loop, so that the processor
    /// overlaps the two chains of dependent products.
    pub fn crba(&self, q: &Vector<N, T>) -> Matrix<N, T> {
        let sincos = Self::sincos(q);
        let mut s = [Vector6::zeros(); N];
        let mut pose = [(Matrix3::zeros(), Vector3::zeros()); N];
        let mut ic = [SpatialInertia::zero(); N];
        let mut acc = match self.fixed.last() {
            Some(last) => last.body,
            None => return Matrix::zeros(),
        };
        // Two independent chains of dependent products in one loop, so that they overlap: the
        // walk root to tip, and the composite inertias tip to root (they need only the sines
        // and cosines).
        self.walk(q, &sincos, |k, sk, _, rot, pos| {
            s[k] = *sk;
            pose[k] = (*rot, *pos);
            let j = N - 1 - k;
            ic[j] = acc;
            if j > 0 {
                self.carry_to_parent_frame(j, &mut acc, sincos[j], q[j]);
                acc.accumulate(&self.fixed[j - 1].body);
            }
        });
        // Column `j` from `Ic_j S_j` turned into the root frame, tip first: the order in which
        // the composite inertias are ready.
        let mut m = Matrix::<N, T>::zeros();
        for j in (0..N).rev() {
            let (n, f, diagonal) = self.own_frame_force(j, &ic[j]);
            m[(j, j)] = diagonal;
            if j == 0 {
                continue;
            }
            let (rot, pos) = &pose[j];
            let f = mat_vec(rot, &f);
            let n = mat_vec(rot, &n) + pos.cross(&f);
            let f = Vector6::new(n[0], n[1], n[2], f[0], f[1], f[2]);
            for i in 0..j {
                let v = s[i].dot(&f);
                m[(i, j)] = v;
                m[(j, i)] = v;
            }
        }
        m
    }

    /// `Ic S_j` for body `j`'s composite inertia `ic` and joint twist, in body `j`'s frame,
    /// where the twist is `(axis, 0)` (revolute) or `(0, axis)` (prismatic): moment, force, and
    /// `M_jj = S_j . (Ic S_j)`.
    #[inline(always)]
    fn own_frame_force(&self, j: usize, ic: &SpatialInertia<T>) -> (Vector3<T>, Vector3<T>, T) {
        let f = &self.fixed[j];
        let (ib, h) = (&ic.ib, &ic.h);
        match (self.links[j].kind, f.aligned) {
            (JointKind::Revolute, Some((c, sign))) => {
                // (ib e_c, e_c x h), times the sign, and ib_cc. (Built whole: a vector written
                // entry by entry at run-time indices and read back at once stalls store
                // forwarding.)
                let z = T::zero();
                let force = match c {
                    0 => Vector3::new(z, -h[2], h[1]),
                    1 => Vector3::new(h[2], z, -h[0]),
                    _ => Vector3::new(-h[1], h[0], z),
                };
                (signed_column(ib, c, sign), force * sign, ib[(c, c)])
            }
            (JointKind::Revolute, None) => {
                let n = mat_vec(ib, &f.axis);
                (n, f.axis.cross(h), f.axis.dot(&n))
            }
            (JointKind::Prismatic, _) => {
                let force = f.axis * ic.m;
                (h.cross(&f.axis), force, f.axis.dot(&force))
            }
        }
    }

    /// `ic`, given in body `j`'s frame, in body `j - 1`'s frame: through joint `j`'s motion
    /// (`(sin, cos)` of `q_j`, or the translation by `q_j`), then its origin's rotation and offset.
    #[inline(always)]
    fn carry_to_parent_frame(&self, j: usize, ic: &mut SpatialInertia<T>, (sn, cs): (T, T), q: T) {
        let f = &self.fixed[j];
        match (self.links[j].kind, f.aligned) {
            (JointKind::Revolute, Some((c, sign))) => {
                rotate_inertia_about_axis(ic, c, &Planar::new(cs, sn * sign))
            }
            (JointKind::Revolute, None) => rotate_inertia(
                ic,
                &(Matrix3::identity() + f.k * sn + f.k2 * (T::one() - cs)),
            ),
            (JointKind::Prismatic, _) => shift_inertia(ic, &(f.axis * q)),
        }
        match f.rot {
            OriginRotation::Identity => {}
            OriginRotation::Axis { c, angle } => rotate_inertia_about_axis(ic, c, &angle),
            OriginRotation::General(r) => rotate_inertia(ic, &r),
        }
        match f.trans {
            Offset::Zero => {}
            Offset::Axis(c, d) => shift_inertia_along_axis(ic, c, d),
            Offset::General(p) => shift_inertia(ic, &p),
        }
    }

    /// The tick's `M` from its root-frame twists and body inertias (already there for the other
    /// terms): the CRBA's backward pass, summing `Ic_j` and filling column `j` with
    /// `S_i . (Ic_j S_j)`, `i <= j`.
    fn crba_at(k: &ChainKinematics<N, T>) -> Matrix<N, T> {
        let (s, body) = (&k.s, &k.body);
        let mut m = Matrix::<N, T>::zeros();
        let mut ic = SpatialInertia::zero();
        for j in (0..N).rev() {
            ic.accumulate(&body[j]);
            let f = ic.mul(&s[j]);
            for i in 0..=j {
                let v = s[i].dot(&f);
                m[(i, j)] = v;
                m[(j, i)] = v;
            }
        }
        m
    }

    /// Composite inertias `Ic_i = sum_{b >= i} I_b`.
    fn composite(k: &ChainKinematics<N, T>) -> [SpatialInertia<T>; N] {
        let mut ic = k.body;
        for i in (0..N.saturating_sub(1)).rev() {
            let next = ic[i + 1];
            ic[i].accumulate(&next);
        }
        ic
    }

    /// `M` and `M'` in `O(n^2)` from kinematics with velocities: with `v_j` the twist of body
    /// `j`, `S_j' = v_j x S_j`, and the rate of each body inertia under its own motion
    /// (`m' = 0`, `h' = m (v_O + w x c)`, `ib' = [w] ic - ic [w] + m (2 c.c' 1 - c' c^T - c c'^T)`),
    /// summed into composite rates `Bc_j`: `M'_ij = S_i'.(Ic_j S_j) + S_i.(Bc_j S_j + Ic_j S_j')`
    /// for `i <= j`.
    fn mass_and_rate_at(&self, k: &ChainKinematics<N, T>) -> (Matrix<N, T>, Matrix<N, T>) {
        let mut ic = k.body;
        let mut rate = [SpatialInertia::zero(); N];
        let two = T::of(2.0);
        for b in 0..N {
            let v = &k.v[b];
            let (w, v_o) = (
                v.fixed_rows::<3>(0).into_owned(),
                v.fixed_rows::<3>(3).into_owned(),
            );
            let (m, c) = (self.links[b].mass, k.com[b]);
            let c_dot = v_o + w.cross(&c);
            let i_c = ic[b].ib - (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * m;
            let wx = skew(&w);
            let ib_dot = wx * i_c - i_c * wx
                + (Matrix3::identity() * (two * c.dot(&c_dot))
                    - c_dot * c.transpose()
                    - c * c_dot.transpose())
                    * m;
            rate[b] = SpatialInertia {
                m: T::zero(),
                h: c_dot * m,
                ib: ib_dot,
            };
        }
        for j in (0..N.saturating_sub(1)).rev() {
            let (next, next_rate) = (ic[j + 1], rate[j + 1]);
            ic[j].accumulate(&next);
            rate[j].accumulate(&next_rate);
        }
        let mut m = Matrix::<N, T>::zeros();
        let mut m_dot = Matrix::<N, T>::zeros();
        for j in 0..N {
            let f = ic[j].mul(&k.s[j]);
            let g = rate[j].mul(&k.s[j]) + ic[j].mul(&k.s_dot[j]);
            for i in 0..=j {
                m[(i, j)] = k.s[i].dot(&f);
                m[(j, i)] = m[(i, j)];
                m_dot[(i, j)] = k.s_dot[i].dot(&f) + k.s[i].dot(&g);
                m_dot[(j, i)] = m_dot[(i, j)];
            }
        }
        (m, m_dot)
    }

    /// `dM/dq_k` for every `k`, from one forward-kinematics pass. With `x[k][i] = S_k x S_i` and
    /// `y[k][j] = Ic_k S_j`, and `m . (s x* f) = -(s x m) . f`:
    /// `dM_ij/dq_k = -x[k][i] . y[j][j]` for `i <= k < j`, and
    /// `-x[k][i] . y[k][j] - y[k][i] . x[k][j]` for `k >= j >= i`.
    fn mass_matrix_gradient(&self, k: &ChainKinematics<N, T>) -> [Matrix<N, T>; N] {
        let ic = Self::composite(k);
        let mut x = [[Vector6::zeros(); N]; N];
        let mut y = [[Vector6::zeros(); N]; N];
        for kk in 0..N {
            for i in 0..=kk {
                x[kk][i] = cross_motion(&k.s[kk], &k.s[i]);
                y[kk][i] = ic[kk].mul(&k.s[i]);
            }
        }
        let mut out = [Matrix::<N, T>::zeros(); N];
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
    pub fn coriolis(&self, q: &Vector<N, T>, qd: &Vector<N, T>) -> Matrix<N, T> {
        let k = self.kinematics(q);
        let dm = self.mass_matrix_gradient(&k);
        let mut m_dot = Matrix::<N, T>::zeros();
        for (kk, d) in dm.iter().enumerate() {
            m_dot += d * qd[kk];
        }
        // C_ij = 1/2 (M'_ij + sum_k (dM_ik/dq_j - dM_jk/dq_i) q'_k)
        Matrix::<N, T>::from_fn(|i, j| {
            let mut c = m_dot[(i, j)];
            for kk in 0..N {
                c += (dm[j][(i, kk)] - dm[i][(j, kk)]) * qd[kk];
            }
            c * T::of(0.5)
        })
    }

    /// Potential energy `V(q) = -sum_b m_b g . c_b(q)` \[J\], zero at the root origin; `G = dV/dq`.
    pub fn potential_energy(&self, q: &Vector<N, T>) -> T {
        // Deliberately through isometries and `Link::motion`, not the fast kinematics: the test
        // `G = dV/dq` then checks one forward kinematics against another.
        let mut pose = Isometry3::identity();
        let mut v = T::zero();
        for (i, l) in self.links.iter().enumerate() {
            pose = pose * l.origin * l.motion(q[i]);
            let c = pose * nalgebra::Point3::from(l.com);
            v -= l.mass * self.gravity.dot(&c.coords);
        }
        v
    }

    /// Gravity torque `G(q) = -S_i . sum_{b >= i} (c_b x m_b g, m_b g)`: RNEA at rest, which
    /// needs only masses and centres of mass.
    pub fn gravity_torque(&self, q: &Vector<N, T>) -> Vector<N, T> {
        let mut s = [Vector6::zeros(); N];
        let mut com = [Vector3::zeros(); N];
        self.walk(q, &Self::sincos(q), |i, si, ci, _, _| {
            s[i] = *si;
            com[i] = *ci;
        });
        self.gravity_from(&s, &com)
    }

    fn gravity_at(&self, k: &ChainKinematics<N, T>) -> Vector<N, T> {
        self.gravity_from(&k.s, &k.com)
    }

    /// `G` from the twists and centres of mass.
    fn gravity_from(&self, s: &[Vector6<T>; N], com: &[Vector3<T>; N]) -> Vector<N, T> {
        let mut tau = Vector::<N, T>::zeros();
        let mut w = Vector6::zeros();
        for i in (0..N).rev() {
            let f = self.gravity * self.links[i].mass;
            let n = com[i].cross(&f);
            w += Vector6::new(n[0], n[1], n[2], f[0], f[1], f[2]);
            tau[i] = -s[i].dot(&w);
        }
        tau
    }
}

impl<T: Real, const N: usize> RobotModel<N, T> for Chain<N, T> {
    type Kinematics = ChainKinematics<N, T>;

    fn mass_matrix(&self, q: &Vector<N, T>) -> Matrix<N, T> {
        self.crba(q)
    }

    fn mass_matrix_dot(&self, q: &Vector<N, T>, qd: &Vector<N, T>) -> Matrix<N, T> {
        let mut k = self.kinematics(q);
        Self::velocities_into(&mut k, qd);
        self.mass_and_rate_at(&k).1
    }

    fn coriolis_matrix(&self, q: &Vector<N, T>, qd: &Vector<N, T>) -> Matrix<N, T> {
        self.coriolis(q, qd)
    }

    fn gravity(&self, q: &Vector<N, T>) -> Vector<N, T> {
        self.gravity_torque(q)
    }

    fn data(&self) -> Data<N, T, ChainKinematics<N, T>> {
        Data::new(ChainKinematics::zeros())
    }

    fn update(
        &self,
        data: &mut Data<N, T, ChainKinematics<N, T>>,
        q: &Vector<N, T>,
        qd: &Vector<N, T>,
        needs: Needs,
    ) {
        let k = &mut data.kinematics;
        let t = &mut data.terms;
        t.q = *q;
        t.qd = *qd;
        self.kinematics_into(k, q, true);
        Self::velocities_into(k, qd);
        if needs.momentum || needs.h || needs.beta {
            let mut hc = Vector6::zeros();
            for i in (0..N).rev() {
                hc += k.body[i].mul(&k.v[i]);
                k.hc[i] = hc;
                t.momentum[i] = k.s[i].dot(&hc);
            }
            if needs.h || needs.beta {
                let g = self.gravity_at(k);
                for i in 0..N {
                    t.h[i] = g[i] - k.s_dot[i].dot(&k.hc[i]);
                }
                t.beta = t.h;
            }
        }
        if needs.mass_dot {
            (t.mass, t.mass_dot) = self.mass_and_rate_at(k);
        } else if needs.mass {
            t.mass = Self::crba_at(k);
        }
        if needs.bias {
            t.bias = self.rnea_at(k, qd, &Vector::zeros());
        }
    }

    fn passivity_torque(
        &self,
        data: &Data<N, T, ChainKinematics<N, T>>,
        v_r: &Vector<N, T>,
        a_r: &Vector<N, T>,
    ) -> Vector<N, T> {
        let k = &data.kinematics;
        let half = T::of(0.5);
        let mut vv = Vector6::zeros();
        let mut acc = self.base_acceleration();
        let mut f = [Vector6::zeros(); N];
        for i in 0..N {
            vv += k.s[i] * v_r[i];
            acc += k.s[i] * a_r[i] + k.s_dot[i] * v_r[i];
            let body = &k.body[i];
            let v = &k.v[i];
            let sym = cross_force(v, &body.mul(&vv)) - body.mul(&cross_motion(v, &vv))
                + cross_force(&vv, &body.mul(v));
            f[i] = body.mul(&acc) + sym * half;
        }
        let mut tau = Vector::<N, T>::zeros();
        let mut total = Vector6::zeros();
        for i in (0..N).rev() {
            total += f[i];
            tau[i] = k.s[i].dot(&total);
        }
        tau
    }

    fn inertia_torque(
        &self,
        data: &Data<N, T, ChainKinematics<N, T>>,
        a: &Vector<N, T>,
        u: &Vector<N, T>,
    ) -> Vector<N, T> {
        let k = &data.kinematics;
        let mut vv = Vector6::zeros();
        let mut acc = Vector6::zeros();
        let mut f = [Vector6::zeros(); N];
        let mut m = [Vector6::zeros(); N];
        for i in 0..N {
            vv += k.s[i] * u[i];
            acc += k.s[i] * a[i] + k.s_dot[i] * u[i];
            let body = &k.body[i];
            let v = &k.v[i];
            m[i] = body.mul(&vv);
            f[i] = body.mul(&acc) + cross_force(v, &m[i]) - body.mul(&cross_motion(v, &vv));
        }
        let mut tau = Vector::<N, T>::zeros();
        let (mut total, mut hc) = (Vector6::zeros(), Vector6::zeros());
        for i in (0..N).rev() {
            total += f[i];
            hc += m[i];
            tau[i] = k.s[i].dot(&total) + k.s_dot[i].dot(&hc);
        }
        tau
    }

    fn bias(&self, q: &Vector<N, T>, qd: &Vector<N, T>) -> Vector<N, T> {
        self.rnea(q, qd, &Vector::zeros())
    }

    fn mass_and_bias(&self, q: &Vector<N, T>, qd: &Vector<N, T>) -> (Matrix<N, T>, Vector<N, T>) {
        let k = self.kinematics(q);
        (Self::crba_at(&k), self.rnea_at(&k, qd, &Vector::zeros()))
    }
}
