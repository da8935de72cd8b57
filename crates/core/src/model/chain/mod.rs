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
//! **Rotor inertia** ([`Chain::with_armature`]): a joint's motor inertia reflected through its
//! gear, `I_a`, adds `diag(I_a)` to `M` and so `I_a q'` to `F`, `I_a q''` to the inverse
//! dynamics and `I_a a` to both controllers' torques; being constant, it changes neither `M'`,
//! `C`, `G` nor `H` (MuJoCo's `armature`, Pinocchio's `Model.armature`).
//!
//! **Joint friction** ([`Chain::with_friction`]): a known friction torque
//! `f(q') = f_v q' + f_c tanh(q' / v_c)` per joint (viscous `f_v`, Coulomb `f_c`, the URDF's
//! `<dynamics damping friction>`), opposing the motion, so that the model is
//! `M q'' + C q' + G + f(q') = tau + d`. It is a velocity-dependent torque as `G` is a
//! position-dependent one: it adds to the bias `C q' + G`, to `H` and `beta` (so the MUDE, the GMO and
//! the NDO subtract it and estimate `d` alone) and to controller (23)'s torque, and to nothing
//! else (`M`, `F`, `M'`, `C` and the rigid-body inverse dynamics [`Chain::rnea`], which stays
//! Pinocchio's, do not change). The USDE knows only `M` and estimates friction with the rest.
//!
//! Reference: R. Featherstone, *Rigid Body Dynamics Algorithms*, Springer 2008, chapters 2 and 5.

use nalgebra::{
    Isometry3, Matrix3, Quaternion, Translation3, Unit, UnitQuaternion, Vector3, Vector6,
};

use super::spatial::SpatialInertia;
use crate::{Matrix, Real, Vector};

mod coriolis;
mod crba;
mod jacobian;
mod regressor;
mod rnea;
mod tick;
mod walk;

pub use jacobian::PointJacobian;
pub use regressor::{Regressors, BODY_PARAMETERS};

use walk::Fixed;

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

/// A serial chain of `N` moving joints on a fixed base, with gravity.
#[derive(Debug, Clone, Copy)]
pub struct Chain<const N: usize, T = f64> {
    links: [Link<T>; N],
    /// The constant parts of each link, in the form the algorithms use.
    fixed: [Fixed<T>; N],
    /// Gravity acceleration in the root frame [m/s^2].
    gravity: Vector3<T>,
    /// Each joint's rotor inertia reflected to it [kg m^2 or kg]: `M` gains `diag(armature)`.
    armature: [T; N],
    /// Each joint's known friction (zero unless set by [`Chain::with_friction`]).
    friction: JointFriction<N, T>,
}

/// The velocity `v_c` [rad/s or m/s] of the Coulomb term `f_c tanh(q' / v_c)` a URDF's
/// `<dynamics friction>` is read with (a URDF holds no velocity; `usde identify` fits with this
/// one by default, so that the identified file means what was fitted).
pub const COULOMB_VELOCITY: f64 = 0.01;

/// Known joint friction `f(q') = viscous q' + coulomb tanh(q' / coulomb_velocity)` per joint,
/// opposing the motion ([`Chain::with_friction`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointFriction<const N: usize, T = f64> {
    /// Viscous coefficient per joint [N m s/rad or N s/m] (URDF `damping`).
    pub viscous: [T; N],
    /// Coulomb torque per joint [N m or N] (URDF `friction`).
    pub coulomb: [T; N],
    /// The velocity `v_c` of the Coulomb term's `tanh` [rad/s or m/s], positive.
    pub coulomb_velocity: T,
}

impl<T: Real, const N: usize> JointFriction<N, T> {
    /// No friction.
    pub fn none() -> Self {
        Self {
            viscous: [T::zero(); N],
            coulomb: [T::zero(); N],
            coulomb_velocity: T::of(COULOMB_VELOCITY),
        }
    }

    /// Whether every coefficient is zero.
    pub fn is_none(&self) -> bool {
        self.viscous
            .iter()
            .chain(&self.coulomb)
            .all(|x| *x == T::zero())
    }

    /// `f(q')`, the torque the friction takes from the drive at velocity `qd`.
    pub fn torque(&self, qd: &Vector<N, T>) -> Vector<N, T> {
        Vector::<N, T>::from_fn(|i, _| {
            self.viscous[i] * qd[i] + self.coulomb[i] * (qd[i] / self.coulomb_velocity).tanh()
        })
    }

    /// Adds `f(q')` to `out` (no-op without friction, so a frictionless model pays nothing).
    #[inline]
    pub(crate) fn add_to(&self, qd: &Vector<N, T>, out: &mut Vector<N, T>) {
        if !self.is_none() {
            *out += self.torque(qd);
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
    /// Joint `index`'s rotor inertia is negative or not finite.
    Armature {
        /// Index of the moving joint.
        index: usize,
    },
    /// Joint `index`'s friction is negative or not finite (or the Coulomb velocity is not
    /// positive, reported at joint 0).
    Friction {
        /// Index of the moving joint.
        index: usize,
    },
    /// The gravity vector is not finite (no joint's fault).
    Gravity,
}

impl ChainError {
    /// The moving joint (0-based, root to tip) whose body or motion is at fault; `None` for
    /// the gravity vector, which is the whole arm's.
    pub fn index(&self) -> Option<usize> {
        match *self {
            ChainError::Mass { index }
            | ChainError::Inertia { index }
            | ChainError::NotFinite { index }
            | ChainError::Singular { index }
            | ChainError::Armature { index }
            | ChainError::Friction { index } => Some(index),
            ChainError::Gravity => None,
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
            ChainError::Armature { .. } => "its rotor inertia must be finite and not negative",
            ChainError::Friction { .. } => {
                "its friction (damping, Coulomb) must be finite and not negative, and the Coulomb \
                 velocity positive"
            }
            ChainError::Gravity => "`gravity` must be 3 finite numbers [m/s^2]",
        }
    }
}

impl core::fmt::Display for ChainError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self.index() {
            Some(index) => write!(f, "joint {index}: {}", self.reason()),
            None => f.write_str(self.reason()),
        }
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
        self.links == o.links
            && self.gravity == o.gravity
            && self.armature == o.armature
            && self.friction == o.friction
    }
}

impl<T: Real, const N: usize> Chain<N, T> {
    /// A chain from its links (root to tip) and the gravity vector in the root frame.
    pub fn new(links: [Link<T>; N], gravity: Vector3<T>) -> Result<Self, ChainError> {
        if !gravity.iter().all(|x| x.is_finite()) {
            return Err(ChainError::Gravity);
        }
        for (index, l) in links.iter().enumerate() {
            if !(l.mass.is_finite() && l.mass >= T::zero()) {
                return Err(ChainError::Mass { index });
            }
            let finite = l.origin.translation.vector.iter().all(|x| x.is_finite())
                && l.origin.rotation.coords.iter().all(|x| x.is_finite())
                && l.axis.iter().all(|x| x.is_finite())
                && l.com.iter().all(|x| x.is_finite());
            if !finite {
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
        let chain = Self::assemble(links, gravity, [T::zero(); N], JointFriction::none());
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

    /// Each joint's rotor inertia reflected to it (zero unless set by
    /// [`Chain::with_armature`]).
    pub fn armature(&self) -> &[T; N] {
        &self.armature
    }

    /// The same chain with each joint's rotor inertia `armature` reflected to it (a motor behind
    /// a gear of ratio `G` reflects `G^2` times its own): `M` gains `diag(armature)`, so do the
    /// momentum `M q'`, inverse dynamics and the controllers' torques; `C`, `G` and `M'` do not
    /// change (it is constant). MuJoCo's `armature` and Drake's `rotor_inertia G^2` are this.
    pub fn with_armature(self, armature: [T; N]) -> Result<Self, ChainError> {
        if let Some(index) = armature
            .iter()
            .position(|a| !(a.is_finite() && *a >= T::zero()))
        {
            return Err(ChainError::Armature { index });
        }
        Ok(Self::assemble(
            self.links,
            self.gravity,
            armature,
            self.friction,
        ))
    }

    /// Each joint's known friction ([`JointFriction::none`] unless set by
    /// [`Chain::with_friction`]).
    pub fn friction(&self) -> &JointFriction<N, T> {
        &self.friction
    }

    /// The same chain with each joint's known friction `f(q')` (see the module docs): the bias,
    /// `H`, `beta` and controller (23)'s torque gain it; `M`, `F`, `M'`, `C` and [`Chain::rnea`]
    /// do not.
    pub fn with_friction(self, friction: JointFriction<N, T>) -> Result<Self, ChainError> {
        let bad = |x: &T| !(x.is_finite() && *x >= T::zero());
        for (index, (v, c)) in friction.viscous.iter().zip(&friction.coulomb).enumerate() {
            if bad(v) || bad(c) {
                return Err(ChainError::Friction { index });
            }
        }
        let v_c = friction.coulomb_velocity;
        if !(v_c.is_finite() && v_c > T::zero()) {
            return Err(ChainError::Friction { index: 0 });
        }
        Ok(Self::assemble(
            self.links,
            self.gravity,
            self.armature,
            friction,
        ))
    }

    /// The same chain with each joint's known viscous friction at most `largest[j]` (a
    /// non-negative bound; the Coulomb term stays): what a loop that cannot hold more keeps of
    /// it ([`crate::dynamic::FrictionCheck`]).
    pub fn with_viscous_at_most(self, largest: &[T; N]) -> Self {
        let mut friction = self.friction;
        for (v, l) in friction.viscous.iter_mut().zip(largest) {
            if *l >= T::zero() && *v > *l {
                *v = *l;
            }
        }
        Self::assemble(self.links, self.gravity, self.armature, friction)
    }

    /// The one path from links to a chain: every derived per-body constant ([`Fixed`]) is
    /// computed here, so no way of changing a chain can leave one stale.
    fn assemble(
        links: [Link<T>; N],
        gravity: Vector3<T>,
        armature: [T; N],
        friction: JointFriction<N, T>,
    ) -> Self {
        Self {
            fixed: core::array::from_fn(|i| Fixed::of(&links[i])),
            links,
            gravity,
            armature,
            friction,
        }
    }

    /// The same chain with another gravity vector.
    pub fn with_gravity(self, gravity: Vector3<T>) -> Self {
        Self::assemble(self.links, gravity, self.armature, self.friction)
    }

    /// The same chain with the mass of the last body scaled by `factor` (a payload), its
    /// rotational inertia scaled alike (its centre of mass stays).
    pub fn with_last_mass_scaled(self, factor: T) -> Self {
        let mut links = self.links;
        if let Some(l) = links.last_mut() {
            l.mass *= factor;
            l.inertia *= factor;
        }
        Self::assemble(links, self.gravity, self.armature, self.friction)
    }

    /// The same chain in another scalar (an `f32` controller's model of an `f64` description).
    pub fn cast<U: Real>(&self) -> Result<Chain<N, U>, ChainError> {
        let links = core::array::from_fn(|i| self.links[i].cast::<U>());
        let of = |a: &[T; N]| a.map(|a| U::of(a.to_f64()));
        let f = &self.friction;
        Chain::new(links, self.gravity.map(|x| U::of(x.to_f64())))?
            .with_armature(of(&self.armature))?
            .with_friction(JointFriction {
                viscous: of(&f.viscous),
                coulomb: of(&f.coulomb),
                coulomb_velocity: U::of(f.coulomb_velocity.to_f64()),
            })
    }
}
