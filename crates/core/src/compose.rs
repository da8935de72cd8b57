//! One home for the pairs this crate composes: the [`Kind`] of estimator + controller (its
//! name, label, what it estimates, its code in the C ABI), the validated [`Gains`] every pair is
//! built from (the only home of the defaults, [`defaults`]), and the one composition
//! [`Kind::compose`] of a kind and its gains into a typed estimator and controller. The runtime
//! controller behind C and Python ([`crate::dynamic`]), the simulator's scenarios and the CLI all
//! compose through it, so a new kind is added here and nowhere else.
//!
//! | kind | estimator | controller | estimates |
//! |---|---|---|---|
//! | `pd` | none (`d_hat = 0`) | (23) | nothing |
//! | `ndo` | the NDO of Chen et al., `L = sigma M^-1` | (23) | `d` |
//! | `usde` | USDE (9) | (15) | `eps = d - H` |
//! | `mude` | MUDE (20) | (23) | `d` |
//! | `gmo` | generalized momentum observer, `K_O = I/k` | (23) | `d` |
//!
//! [`Kind::compose`] cannot fail: every value it needs was checked when the [`Gains`] were
//! built, and the estimator and controller were built there too.
//!
//! ```
//! use usde_core::compose::{Compose, Gains, Kind};
//! use usde_core::controller::Controller;
//! use usde_core::estimator::Estimator;
//!
//! struct Needs;
//! impl Compose<2, f64> for Needs {
//!     type Output = usde_core::model::Needs;
//!     fn pair<E: Estimator<2> + 'static, C: Controller<2> + 'static>(self, _: E, _: C) -> Self::Output {
//!         E::NEEDS.or(C::NEEDS)
//!     }
//! }
//! let gains = Gains::<2>::for_model(&usde_core::model::Scara::paper())?;
//! let kind: Kind = "usde".parse()?;
//! assert_eq!(kind.label(), "USDE");
//! assert!(kind.compose(&gains, Needs).momentum);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use core::fmt;
use core::str::FromStr;

use crate::controller::{Controller, MudeControl, UsdeControl};
use crate::error::{positive, positive_definite, Error};
use crate::estimator::{Estimator, Gmo, Mude, Ndo, NdoScheme, NoEstimator, Quantity, Usde};
use crate::{Matrix, Real};

/// The defaults every binding, scenario and command starts from, in one place. They are this
/// project's (tuned on the paper's SCARA at 1 kHz), not the paper's: the paper's simulation uses
/// `k = 0.01` and its experiment `k = 0.3` (Remark 2), both with `K = 5 I` and `eta = I`.
pub mod defaults {
    /// The filter constant `k` \[s\] of the USDE, MUDE and GMO (`K_O = I/k`).
    pub const K: f64 = 0.02;
    /// `eta` of the sliding variable `S = e' + eta e` (14) on every joint \[1/s\].
    pub const ETA: f64 = 1.0;
    /// The NDO's `sigma` \[1/s\] (`L = sigma M^-1`), the paper's value.
    pub const SIGMA: f64 = 50.0;
    /// The nominal control period \[s\] (1 kHz).
    pub const PERIOD: f64 = 1e-3;
    /// The bandwidth \[rad/s\] of the default feedback on an arm sized at run time: joint `i`
    /// gets `K_i = BANDWIDTH M_ii(0)`, so that `K_i / M_ii` (the rate at which `S` decays) means
    /// the same on every arm (a wrist of 4e-5 kg m^2 and a shoulder of 3 kg m^2 alike).
    ///
    /// 40 rad/s: the USDE's tracking error is about its estimate's lag, `k` times the rate of
    /// change of gravity and Coriolis along the motion, over `K` (Theorem 1). At 10 rad/s
    /// light arms with heavy gravity missed 0.05 rad on the README's quick start (the Talos arm
    /// by 0.109 rad, the Z1 0.065, the SO-101 0.075); at 40 rad/s the worst of nine
    /// third-party arms is 0.034 rad. `K_i h / M_ii` is then 0.04 at 1 kHz, 25 times inside
    /// [`MAX_LOOP_GAIN`]: an inertia in the file 25 times too small is still refused, not run.
    pub const BANDWIDTH: f64 = 40.0;
    /// The bandwidth \[rad/s\] of the runaway brake ([`crate::control_loop::OnRunaway::Damp`]):
    /// `D_i = min(K_i, BRAKE_BANDWIDTH M_ii(0))`. Kept at 10 /s whatever the feedback's, so that
    /// the sampled brake (whose coupled eigenvalues exceed `D_i / M_ii`) stays far from its own
    /// stability limit: `D h / M` is a hundredth at 1 kHz.
    pub const BRAKE_BANDWIDTH: f64 = 10.0;

    /// The one rule for the default feedback gain `K_i` (`K1` of (15), `K2` of (23)) of a joint
    /// whose inertia at the zero pose is `M_ii(0)`: [`BANDWIDTH`] `M_ii(0)`. Every front end, the
    /// scenarios and [`super::Gains::for_model`] use it (the paper's own `K = 5 I` is its SCARA's).
    pub fn feedback_gain(m_ii: f64) -> f64 {
        BANDWIDTH * m_ii
    }

    /// The runaway brake's gain cap on a joint of inertia `M_ii(0)`: [`BRAKE_BANDWIDTH`] `M_ii(0)`.
    pub fn brake_gain(m_ii: f64) -> f64 {
        BRAKE_BANDWIDTH * m_ii
    }
    /// The limits every loop is built with (kept in [`crate::limits`], a leaf module that the
    /// error messages read too).
    pub use crate::limits::{
        MAX_LOOP_GAIN, RUNAWAY_ERROR_M, RUNAWAY_ERROR_RAD, RUNAWAY_VELOCITY_FACTOR,
        RUNAWAY_VELOCITY_M_S, RUNAWAY_VELOCITY_RAD_S,
    };
}

/// Which estimator, with which controller: the five pairs of the paper's comparisons. Ordered as
/// `Kind::ALL`; its discriminant is its code in the C ABI (`Kind::code`, `USDE_ESTIMATOR_*`).
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "lowercase")
)]
pub enum Kind {
    /// Controller (23) with no estimate: a computed torque with a PD-like feedback.
    Pd = 4,
    /// The NDO of Chen et al. with controller (23).
    Ndo = 2,
    /// The USDE (9) with controller (15): knows only `M`.
    Usde = 0,
    /// The MUDE (20) with controller (23).
    Mude = 1,
    /// The generalized momentum observer (`K_O = I/k`) with controller (23).
    Gmo = 3,
}

impl PartialOrd for Kind {
    fn partial_cmp(&self, other: &Self) -> Option<core::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Kind {
    /// By position in [`Kind::ALL`] (the order of the paper's figures).
    fn cmp(&self, other: &Self) -> core::cmp::Ordering {
        self.index().cmp(&other.index())
    }
}

/// A name that is no [`Kind`]'s; its message lists the names there are.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct UnknownKind;

impl fmt::Display for UnknownKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("unknown estimator; expected one of ")?;
        for (i, k) in Kind::ALL.iter().enumerate() {
            if i > 0 {
                f.write_str(", ")?;
            }
            f.write_str(k.name())?;
        }
        Ok(())
    }
}

impl core::error::Error for UnknownKind {}

impl Kind {
    /// Every kind, in the order of the paper's figures.
    pub const ALL: [Kind; 5] = [Kind::Pd, Kind::Ndo, Kind::Usde, Kind::Mude, Kind::Gmo];

    /// The name in files, flags, `metrics.json`, Python and C: `pd`, `ndo`, `usde`, `mude`,
    /// `gmo`.
    pub const fn name(self) -> &'static str {
        match self {
            Kind::Pd => "pd",
            Kind::Ndo => "ndo",
            Kind::Usde => "usde",
            Kind::Mude => "mude",
            Kind::Gmo => "gmo",
        }
    }

    /// The label in figures and tables.
    pub const fn label(self) -> &'static str {
        match self {
            Kind::Pd => "PD",
            Kind::Ndo => "NDO",
            Kind::Usde => "USDE",
            Kind::Mude => "MUDE",
            Kind::Gmo => "GMO",
        }
    }

    /// One line for help texts: the estimator, its controller and what the pair knows.
    pub const fn summary(self) -> &'static str {
        match self {
            Kind::Pd => "controller (23) with no estimate (a computed torque with M, C, G)",
            Kind::Ndo => "the NDO of Chen et al. (L = sigma M^-1) with controller (23)",
            Kind::Usde => "USDE (9) with controller (15): knows only M",
            Kind::Mude => "MUDE (20) with controller (23): knows M, C, G",
            Kind::Gmo => "generalized momentum observer (K_O = I/k) with controller (23)",
        }
    }

    /// What the estimate stands for (the estimator's [`Estimator::QUANTITY`]).
    pub const fn quantity(self) -> Quantity {
        match self {
            Kind::Pd => <NoEstimator as Estimator<1>>::QUANTITY,
            Kind::Ndo => <Ndo as Estimator<1>>::QUANTITY,
            Kind::Usde => <Usde as Estimator<1>>::QUANTITY,
            Kind::Mude => <Mude as Estimator<1>>::QUANTITY,
            Kind::Gmo => <Gmo<1> as Estimator<1>>::QUANTITY,
        }
    }

    /// Its position in [`Kind::ALL`] (for tables indexed by kind).
    pub const fn index(self) -> usize {
        let mut i = 0;
        while i < Self::ALL.len() {
            if Self::ALL[i] as u32 == self as u32 {
                return i;
            }
            i += 1;
        }
        // Every kind is in ALL (tested), so the loop returns.
        Self::ALL.len()
    }

    /// The kind of a name as [`Kind::name`] spells it.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }

    /// Its code in the C ABI (`USDE_ESTIMATOR_*`), its discriminant: stable, whatever the order
    /// of [`Kind::ALL`].
    pub const fn code(self) -> u32 {
        self as u32
    }

    /// The kind of a C ABI code, if there is one.
    pub fn from_code(code: u32) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.code() == code)
    }

    /// Builds this kind's estimator and controller from `gains` and hands them to `to`, typed.
    /// It cannot fail: [`Gains`] holds them built and validated.
    pub fn compose<const N: usize, T: Real, V: Compose<N, T>>(
        self,
        gains: &Gains<N, T>,
        to: V,
    ) -> V::Output {
        let g = gains;
        match self {
            Kind::Pd => to.pair(NoEstimator, g.mude_control),
            Kind::Ndo => to.pair(g.ndo, g.mude_control),
            Kind::Usde => to.pair(g.usde, g.usde_control),
            Kind::Mude => to.pair(g.mude, g.mude_control),
            Kind::Gmo => to.pair(g.gmo, g.mude_control),
        }
    }
}

impl fmt::Display for Kind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Kind {
    type Err = UnknownKind;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::from_name(s.trim()).ok_or(UnknownKind)
    }
}

impl TryFrom<u32> for Kind {
    type Error = UnknownKind;

    fn try_from(code: u32) -> Result<Self, Self::Error> {
        Self::from_code(code).ok_or(UnknownKind)
    }
}

/// What receives a composed pair, typed: a loop to bind, a simulation to run. Generic over the
/// estimator and controller, so the pair keeps its static types (no boxing per tick).
pub trait Compose<const N: usize, T: Real> {
    /// What the receiver makes of the pair.
    type Output;
    /// Takes the estimator and the controller of one [`Kind`].
    fn pair<E, C>(self, estimator: E, controller: C) -> Self::Output
    where
        E: Estimator<N, T> + 'static,
        C: Controller<N, T> + 'static;
}

/// The parameters of every pair, validated once: the filter constant `k` \[s\] (USDE, MUDE, GMO),
/// the feedback gain `K` (`K1` of (15), `K2` of (23)) and `eta` of (14), both symmetric positive
/// definite, and the NDO's `sigma` \[1/s\] and sampled scheme. Holds each pair's estimator and
/// controller, built from them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gains<const N: usize, T: Real = f64> {
    k: T,
    feedback: Matrix<N, T>,
    eta: Matrix<N, T>,
    sigma: T,
    usde: Usde<T>,
    mude: Mude<T>,
    gmo: Gmo<N, T>,
    ndo: Ndo<T>,
    usde_control: UsdeControl<N, T>,
    mude_control: MudeControl<N, T>,
}

impl<const N: usize, T: Real> Gains<N, T> {
    /// Checks every value (naming the refused one: `k`, `K`, `eta`, `sigma`) and builds the
    /// pairs' estimators and controllers.
    pub fn new(
        k: T,
        feedback: Matrix<N, T>,
        eta: Matrix<N, T>,
        sigma: T,
        ndo_scheme: NdoScheme,
    ) -> Result<Self, Error> {
        let k = positive("k", k)?;
        let feedback = positive_definite("K", feedback)?;
        let eta = positive_definite("eta", eta)?;
        let sigma = positive("sigma", sigma)?;
        Ok(Self {
            k,
            feedback,
            eta,
            sigma,
            usde: Usde::new(k)?,
            mude: Mude::new(k)?,
            gmo: Gmo::with_filter_constant(k)?,
            ndo: Ndo::new(sigma)?.with_scheme(ndo_scheme),
            usde_control: UsdeControl::new(feedback, eta)?,
            mude_control: MudeControl::new(feedback, eta)?,
        })
    }

    /// As [`Gains::new`] with diagonal `K` and `eta` from per-joint slices (`N` entries each,
    /// every one positive).
    pub fn diagonal(
        k: T,
        feedback: &[T],
        eta: &[T],
        sigma: T,
        ndo_scheme: NdoScheme,
    ) -> Result<Self, Error> {
        Self::new(
            k,
            crate::error::diagonal("K", feedback)?,
            crate::error::diagonal("eta", eta)?,
            sigma,
            ndo_scheme,
        )
    }

    /// The gains of an estimator run alone (with [`crate::controller::NoControl`]): `k`,
    /// `sigma` and the NDO scheme checked, the controllers' `K` and `eta` the identity (built,
    /// never used).
    pub fn estimators(k: T, sigma: T, ndo_scheme: NdoScheme) -> Result<Self, Error> {
        let id = Matrix::<N, T>::identity();
        Self::new(k, id, id, sigma, ndo_scheme)
    }

    /// The [`defaults`] for `model`: `k`, `K_i` by [`defaults::feedback_gain`] of each
    /// `M_ii(0)`, `eta I`, `sigma`, the exponential NDO scheme.
    pub fn for_model<R: crate::model::RobotModel<N, T>>(model: &R) -> Result<Self, Error> {
        let m = model.mass_matrix(&crate::Vector::<N, T>::zeros());
        let feedback = Matrix::<N, T>::from_fn(|i, j| {
            if i == j {
                T::of(defaults::feedback_gain(m[(i, i)].to_f64()))
            } else {
                T::zero()
            }
        });
        Self::new(
            T::of(defaults::K),
            feedback,
            Matrix::<N, T>::identity() * T::of(defaults::ETA),
            T::of(defaults::SIGMA),
            NdoScheme::Exponential,
        )
    }

    /// The filter constant `k` \[s\].
    pub fn k(&self) -> T {
        self.k
    }

    /// The feedback gain `K`.
    pub fn feedback(&self) -> &Matrix<N, T> {
        &self.feedback
    }

    /// `eta`.
    pub fn eta(&self) -> &Matrix<N, T> {
        &self.eta
    }

    /// The NDO's `sigma` \[1/s\].
    pub fn sigma(&self) -> T {
        self.sigma
    }

    /// The NDO's sampled scheme.
    pub fn ndo_scheme(&self) -> NdoScheme {
        self.ndo.scheme()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_kind_is_listed_once_with_its_own_name_index_and_code() {
        for (i, k) in Kind::ALL.iter().enumerate() {
            assert_eq!(k.index(), i);
            assert_eq!(Kind::from_name(k.name()), Some(*k));
            assert_eq!(k.name().parse::<Kind>(), Ok(*k));
            assert_eq!(Kind::try_from(k.code()), Ok(*k));
            assert_eq!(Kind::ALL.iter().filter(|o| o.code() == k.code()).count(), 1);
        }
        assert!(Kind::ALL.windows(2).all(|w| w[0] < w[1]));
        assert_eq!(Kind::try_from(17), Err(UnknownKind));
        let message = "lqr".parse::<Kind>().unwrap_err().to_string();
        for k in Kind::ALL {
            assert!(message.contains(k.name()), "{message}");
        }
    }

    #[test]
    fn default_gains_follow_the_one_rule_in_both_scalars() {
        let arm = crate::model::Scara::paper();
        let m = crate::model::RobotModel::mass_matrix(&arm, &crate::Vector::<2>::zeros());
        let g = Gains::<2>::for_model(&arm).unwrap();
        assert_eq!(g.k(), defaults::K);
        for i in 0..2 {
            assert_eq!(g.feedback()[(i, i)], defaults::BANDWIDTH * m[(i, i)]);
        }
        assert_eq!(g.feedback()[(0, 1)], 0.0);
        assert_eq!(g.eta()[(0, 0)], defaults::ETA);
        assert_eq!(g.sigma(), defaults::SIGMA);
        let f = Gains::<2, f32>::for_model(&crate::model::Scara::<f32>::paper()).unwrap();
        assert_eq!(f.k(), defaults::K as f32);
    }

    #[test]
    fn gains_name_the_refused_value() {
        let id = Matrix::<2>::identity();
        let scheme = NdoScheme::Exponential;
        let name = |r: Result<Gains<2>, Error>| r.unwrap_err().name();
        assert_eq!(name(Gains::new(0.0, id, id, 50.0, scheme)), "k");
        assert_eq!(name(Gains::new(f64::NAN, id, id, 50.0, scheme)), "k");
        assert_eq!(name(Gains::new(0.02, -id, id, 50.0, scheme)), "K");
        assert_eq!(
            name(Gains::new(0.02, id, id * f64::NAN, 50.0, scheme)),
            "eta"
        );
        assert_eq!(name(Gains::new(0.02, id, id, -1.0, scheme)), "sigma");
        assert_eq!(
            name(Gains::diagonal(0.02, &[1.0], &[1.0, 1.0], 50.0, scheme)),
            "K"
        );
    }

    /// The composition hands over the pair the kind names, built from the gains.
    #[test]
    fn compose_builds_each_kinds_own_pair() {
        use crate::model::Needs;
        struct Probe;
        impl Compose<2, f64> for Probe {
            type Output = (Quantity, Needs, &'static str, &'static str);
            fn pair<E: Estimator<2> + 'static, C: Controller<2> + 'static>(
                self,
                _: E,
                _: C,
            ) -> Self::Output {
                let (e, c) = (core::any::type_name::<E>(), core::any::type_name::<C>());
                (E::QUANTITY, E::NEEDS, e, c)
            }
        }
        // The type's own name, without its path and parameters (`usde_core::estimator::Mude<2>`).
        fn short(name: &str) -> &str {
            let bare = name.split('<').next().unwrap_or(name);
            bare.rsplit("::").next().unwrap_or(bare)
        }
        let g = Gains::<2>::for_model(&crate::model::Scara::paper()).unwrap();
        // Each kind's estimator and controller by type: a swap of two kinds in `compose` (the
        // MUDE's and the GMO's share a quantity and a controller) fails here.
        let expected = [
            (Kind::Pd, "NoEstimator", "MudeControl"),
            (Kind::Ndo, "Ndo", "MudeControl"),
            (Kind::Usde, "Usde", "UsdeControl"),
            (Kind::Mude, "Mude", "MudeControl"),
            (Kind::Gmo, "Gmo", "MudeControl"),
        ];
        assert_eq!(expected.len(), Kind::ALL.len());
        for (k, estimator, controller) in expected {
            let (quantity, _, e, c) = k.compose(&g, Probe);
            assert_eq!(quantity, k.quantity(), "{k}");
            assert_eq!((short(e), short(c)), (estimator, controller), "{k}");
        }
        assert!(Kind::Usde.compose(&g, Probe).1.momentum);
        assert_eq!(Kind::Pd.compose(&g, Probe).1, Needs::NONE);
    }
}
