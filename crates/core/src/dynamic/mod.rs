//! One loop object with its sizes known at run time: what the C ABI and the Python package wrap
//! (feature `alloc`). Here an arm's joint count (a URDF's) becomes the compile-time `N`
//! ([`crate::with_dof!`], over the one list of sizes in [`crate::dof`]) and a [`Kind`](crate::compose::Kind) named at
//! run time becomes the types of [`SampledLoop`](crate::control_loop::SampledLoop) ([`Kind::compose`](crate::compose::Kind::compose)): [`DynController`]
//! boxes one `SampledLoop` with its model and state when it is built, and then every
//! [`DynController::step`] is that loop's `step` (no allocation, no panic, bounded time), with
//! slices in and out checked against the joint count.
//!
//! ```
//! use usde_core::compose::Kind;
//! use usde_core::dynamic::{Config, DynArm, DynController};
//! let arm = DynArm::scara();
//! let mut ctl = DynController::new(&arm, &Config::new(Kind::Usde, 2, 1e-3))?;
//! let mut tau = [0.0; 2];
//! let status = ctl.step(&[0.1, 0.0], &[0.0, 0.0], 1e-3, None, &[0.0; 2], &[0.0; 2], &[0.0; 2], &mut tau)?;
//! assert!(status.is_ok() && tau.iter().all(|t| t.is_finite()));
//! # Ok::<(), usde_core::error::Error>(())
//! ```

extern crate alloc;

use alloc::vec::Vec;

use crate::error::Error;
use crate::model::{Chain, ChainError, JointFriction, Link, RobotModel, Scara};
use crate::Vector;

pub use crate::dof::MAX_DOF;

mod controller;
mod detector;
mod observer;
mod regressor;
mod wrench;

pub use controller::{steep_friction, Config, DynController, FrictionCheck, FrictionClamp};
pub use detector::{DynContact, DynDetection, DynDetector};
pub use observer::DynObserver;
pub use wrench::{DynGuide, DynWrench, Point};

#[doc(hidden)]
#[macro_export]
macro_rules! __dyn_arm_enum {
    ([] $(($d:literal $v:ident))*) => {
        /// An arm whose joint count is known at run time: the paper's SCARA or a serial chain of
        /// 1 to [`MAX_DOF`] joints. (Built once and copied into each controller, so the size of
        /// the largest chain is not worth a box.)
        #[allow(clippy::large_enum_variant)]
        #[derive(Debug, Clone)]
        pub enum DynArm {
            /// The paper's SCARA (26).
            Scara(Scara),
            $(
                #[doc(hidden)]
                $v(Chain<$d>),
            )*
        }
    };
}

crate::__dofs!(__dyn_arm_enum![]);

/// Why an arm could not be built from links.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ArmError {
    /// No links, or more than [`MAX_DOF`].
    JointCount(usize),
    /// A link was refused.
    Chain(ChainError),
}

impl core::fmt::Display for ArmError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ArmError::JointCount(n) => {
                write!(f, "{n} moving joints; 1 to {MAX_DOF} are supported")
            }
            ArmError::Chain(e) => e.fmt(f),
        }
    }
}

impl core::error::Error for ArmError {}

/// Each joint's terms beyond the rigid bodies, for [`DynArm::chain_with`]: one value per joint,
/// or an empty slice for none.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct JointTerms<'a> {
    /// Rotor inertia reflected to the joint [kg m^2 or kg].
    pub armature: &'a [f64],
    /// Viscous friction [N m s/rad or N s/m].
    pub viscous: &'a [f64],
    /// Coulomb friction [N m or N].
    pub coulomb: &'a [f64],
}

#[doc(hidden)]
#[macro_export]
macro_rules! __with_arm_arms {
    ([$arm:expr, $m:ident, $n:ident, $body:expr] $(($d:literal $v:ident))*) => {
        match $arm {
            $crate::dynamic::DynArm::Scara($m) => {
                const $n: usize = 2;
                $body
            }
            $(
                $crate::dynamic::DynArm::$v($m) => {
                    const $n: usize = $d;
                    $body
                }
            )*
        }
    };
}

/// Runs `$body` with `$m` bound to the arm's model and `N` to its joint count.
macro_rules! with_arm {
    ($arm:expr, $m:ident, $n:ident => $body:expr) => {
        crate::__dofs!(__with_arm_arms![$arm, $m, $n, $body])
    };
}
pub(crate) use with_arm;

#[doc(hidden)]
#[macro_export]
macro_rules! __chain_arms {
    ([$links:expr, $g:expr, $make:ident] $(($d:literal $v:ident))*) => {
        match $links.len() {
            $( $d => $crate::dynamic::DynArm::$v($make::<$d>($links, $g)?), )*
            n => return Err(ArmError::JointCount(n)),
        }
    };
}

impl DynArm {
    /// The paper's SCARA, Table I.
    pub fn scara() -> Self {
        DynArm::Scara(Scara::paper())
    }

    /// A serial chain from its links (root to tip) and gravity in the root frame [m/s^2].
    pub fn chain(links: &[Link], gravity: [f64; 3]) -> Result<Self, ArmError> {
        Self::chain_with(links, JointTerms::default(), gravity)
    }

    /// [`DynArm::chain`] with each joint's rotor inertia ([`Chain::with_armature`]) and known
    /// friction ([`Chain::with_friction`], Coulomb velocity
    /// [`COULOMB_VELOCITY`](crate::model::COULOMB_VELOCITY)).
    pub fn chain_with(
        links: &[Link],
        terms: JointTerms<'_>,
        gravity: [f64; 3],
    ) -> Result<Self, ArmError> {
        fn make<const N: usize>(
            links: &[Link],
            (g, t): ([f64; 3], JointTerms<'_>),
        ) -> Result<Chain<N>, ArmError> {
            let array: [Link; N] = core::array::from_fn(|i| links[i]);
            let each = |v: &[f64]| -> [f64; N] {
                core::array::from_fn(|i| v.get(i).copied().unwrap_or(0.0))
            };
            Chain::new(array, g.into())
                .and_then(|c| c.with_armature(each(t.armature)))
                .and_then(|c| {
                    c.with_friction(JointFriction {
                        viscous: each(t.viscous),
                        coulomb: each(t.coulomb),
                        coulomb_velocity: crate::model::COULOMB_VELOCITY,
                    })
                })
                .map_err(ArmError::Chain)
        }
        for v in [terms.armature, terms.viscous, terms.coulomb] {
            if !v.is_empty() && v.len() != links.len() {
                return Err(ArmError::JointCount(v.len()));
            }
        }
        let g = (gravity, terms);
        Ok(crate::__dofs!(__chain_arms![links, g, make]))
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        with_arm!(self, _m, N => N)
    }

    /// Whether each joint is prismatic (the SCARA's are revolute).
    pub fn prismatic(&self) -> Vec<bool> {
        with_arm!(self, m, N => {
            let _ = N;
            Kinds::prismatic(m)
        })
    }

    /// `M(q)`, `C(q, q')` (Christoffel), `G(q)` and inverse dynamics `M q'' + C q' + G`, into
    /// row-major slices (`m` and `c` hold `dof^2` entries, the others `dof`).
    #[allow(clippy::too_many_arguments)]
    pub fn dynamics(
        &self,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        m: &mut [f64],
        c: &mut [f64],
        g: &mut [f64],
        tau: &mut [f64],
    ) -> Result<(), Error> {
        with_arm!(self, model, N => {
            let (q, qd, qdd) = (vector::<N>("q", q)?, vector::<N>("qd", qd)?, vector::<N>("qdd", qdd)?);
            check_len("M", m, N * N)?;
            check_len("C", c, N * N)?;
            check_len("g", g, N)?;
            check_len("tau", tau, N)?;
            let mass = model.mass_matrix(&q);
            let cor = model.coriolis_matrix(&q, &qd);
            let grav = model.gravity(&q);
            let inv = mass * qdd + cor * qd + grav;
            for i in 0..N {
                for j in 0..N {
                    m[i * N + j] = mass[(i, j)];
                    c[i * N + j] = cor[(i, j)];
                }
                g[i] = grav[i];
                tau[i] = inv[i];
            }
            Ok(())
        })
    }
}

impl DynArm {
    /// `M'(q, q')` into a row-major slice of `dof^2` entries.
    pub fn mass_matrix_dot(&self, q: &[f64], qd: &[f64], out: &mut [f64]) -> Result<(), Error> {
        with_arm!(self, model, N => {
            let (q, qd) = (vector::<N>("q", q)?, vector::<N>("qd", qd)?);
            check_len("Mdot", out, N * N)?;
            let m_dot = model.mass_matrix_dot(&q, &qd);
            for i in 0..N {
                for j in 0..N {
                    out[i * N + j] = m_dot[(i, j)];
                }
            }
            Ok(())
        })
    }
}

impl DynArm {
    /// `H = -M'(q, q') q' + C(q, q') q' + G(q) + f(q')` of eq. (2), with the model's known
    /// friction: the part of the dynamics the USDE lumps into `eps = d - H` (eq. 4).
    pub fn h(&self, q: &[f64], qd: &[f64], out: &mut [f64]) -> Result<(), Error> {
        with_arm!(self, model, N => {
            let (q, qd) = (vector::<N>("q", q)?, vector::<N>("qd", qd)?);
            check_len("H", out, N)?;
            out.copy_from_slice(RobotModel::h(model, &q, &qd).as_slice());
            Ok(())
        })
    }
}

impl DynArm {
    /// The model's known joint friction `f(q')` into `out` ([`Chain::with_friction`]; zero for
    /// the SCARA and for a chain without it).
    pub fn friction(&self, qd: &[f64], out: &mut [f64]) -> Result<(), Error> {
        with_arm!(self, model, N => {
            let qd = vector::<N>("qd", qd)?;
            check_len("friction", out, N)?;
            out.copy_from_slice(RobotModel::friction_torque(model, &qd).as_slice());
            Ok(())
        })
    }
}

/// A model's known friction per joint, as [`DynArm::friction_terms`] gives it.
#[derive(Debug, Clone, PartialEq)]
pub struct FrictionTerms {
    /// Viscous friction per joint [N m s/rad or N s/m].
    pub viscous: Vec<f64>,
    /// Coulomb friction per joint [N m or N].
    pub coulomb: Vec<f64>,
    /// The velocity of the Coulomb term's `tanh` [rad/s or m/s].
    pub coulomb_velocity: f64,
}

impl DynArm {
    /// The model's known friction per joint (zeros for the SCARA and for a chain without it).
    pub fn friction_terms(&self) -> FrictionTerms {
        with_arm!(self, m, N => {
            let _ = N;
            m.friction_terms()
        })
    }

    /// The same arm with each joint's known viscous friction at most `largest[j]`
    /// ([`Chain::with_viscous_at_most`]; one non-negative bound per joint).
    pub fn with_viscous_at_most(&self, largest: &[f64]) -> Result<Self, Error> {
        check_len("friction bound", largest, self.dof())?;
        let mut out = self.clone();
        with_arm!(&mut out, m, N => {
            let _ = N;
            m.cap_viscous(largest);
        });
        Ok(out)
    }
}

/// A model's known friction (a chain's; the SCARA has none).
pub(crate) trait Friction {
    fn friction_terms(&self) -> FrictionTerms;
    fn cap_viscous(&mut self, largest: &[f64]);
}

impl Friction for Scara {
    fn friction_terms(&self) -> FrictionTerms {
        FrictionTerms {
            viscous: alloc::vec![0.0; 2],
            coulomb: alloc::vec![0.0; 2],
            coulomb_velocity: crate::model::COULOMB_VELOCITY,
        }
    }
    fn cap_viscous(&mut self, _largest: &[f64]) {}
}

impl<const N: usize> Friction for Chain<N> {
    fn friction_terms(&self) -> FrictionTerms {
        let f = self.friction();
        FrictionTerms {
            viscous: f.viscous.to_vec(),
            coulomb: f.coulomb.to_vec(),
            coulomb_velocity: f.coulomb_velocity,
        }
    }
    fn cap_viscous(&mut self, largest: &[f64]) {
        *self = self.with_viscous_at_most(&core::array::from_fn(|i| largest[i]));
    }
}

/// Which joints of a model move along their axis.
trait Kinds {
    fn prismatic(&self) -> Vec<bool>;
}

impl Kinds for Scara {
    fn prismatic(&self) -> Vec<bool> {
        alloc::vec![false; 2]
    }
}

impl<const N: usize> Kinds for Chain<N> {
    fn prismatic(&self) -> Vec<bool> {
        self.links()
            .iter()
            .map(|l| l.kind == crate::model::JointKind::Prismatic)
            .collect()
    }
}

pub(crate) fn check_len(name: &'static str, s: &[f64], n: usize) -> Result<(), Error> {
    if s.len() == n {
        Ok(())
    } else {
        Err(Error::DimensionMismatch {
            name,
            expected: n,
            got: s.len(),
        })
    }
}

pub(crate) fn vector<const N: usize>(name: &'static str, s: &[f64]) -> Result<Vector<N>, Error> {
    check_len(name, s, N)?;
    Ok(Vector::<N>::from_column_slice(s))
}
