//! A point's Jacobian and the tool wrench of a [`DynArm`], sized at run time
//! ([`Chain::point_jacobian`], [`Wrench::of`]): what the bindings and the offline tools call
//! per sample, without allocating.

use crate::error::Error;
use crate::model::{Chain, PointJacobian, Scara};
use crate::wrench::{Damping, Frame, WarmStart, Wrench};
use crate::Vector;

use super::{check_len, vector, with_arm, DynArm};

/// Where a wrench is asked: a body (0-based, root to tip), a point in its frame \[m\], and the
/// axes a wrench "in the link's frame" is given in (a link held to the body with its own
/// rotation, UR's `tool0`: its axes in the body's frame, row-major; the identity for the body's
/// own link).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    /// The body, 0-based from the root.
    pub body: usize,
    /// The point in the body's frame \[m\].
    pub offset: [f64; 3],
    /// The link's axes in the body's frame (row-major rotation matrix).
    pub axes: [f64; 9],
}

impl Point {
    /// The point `offset` on the body's own link.
    pub fn on_body(body: usize, offset: [f64; 3]) -> Self {
        Self {
            body,
            offset,
            axes: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        }
    }
}

impl DynArm {
    /// The Jacobian of `at` at `q` into `j`, row-major (6 rows: linear then angular velocity in
    /// the root frame; `dof` columns).
    pub fn point_jacobian(&self, q: &[f64], at: &Point, j: &mut [f64]) -> Result<(), Error> {
        with_arm!(self, model, N => {
            let q = vector::<N>("q", q)?;
            check_len("J", j, 6 * N)?;
            let jac = Points::<N>::jacobian(model, &q, at)?;
            for r in 0..6 {
                for c in 0..N {
                    j[r * N + c] = jac.j[(r, c)];
                }
            }
            Ok(())
        })
    }

    /// The wrench at `at` whose joint torque is `tau_ext` ([`Wrench::of`]), in `frame`, less
    /// `tare` (force then torque).
    pub fn wrench(
        &self,
        q: &[f64],
        at: &Point,
        tau_ext: &[f64],
        damping: &Damping,
        frame: Frame,
        tare: &[f64; 6],
    ) -> Result<Wrench, Error> {
        check_damping(damping)?;
        DynWrench::estimate(
            self,
            q,
            at,
            tau_ext,
            damping,
            frame,
            tare,
            &mut WarmStart::default(),
        )
    }
}

/// `lambda` finite and not negative, `epsilon` positive and finite.
fn check_damping(damping: &Damping) -> Result<(), Error> {
    if !damping.lambda.is_finite() {
        return Err(Error::NotFinite { name: "lambda" });
    }
    if damping.lambda < 0.0 {
        return Err(Error::NonPositive {
            name: "lambda",
            value: damping.lambda,
        });
    }
    if !(damping.epsilon > 0.0 && damping.epsilon.is_finite()) {
        return Err(Error::NonPositive {
            name: "epsilon",
            value: damping.epsilon,
        });
    }
    Ok(())
}

/// A force/torque sensor without the sensor, per tick: the wrench at one point of an arm from
/// each sample's external joint torque ([`Wrench::tracked`], each sample's eigenproblem started
/// from the last one's), with a tare. Built once (this copies the arm); [`DynWrench::step`]
/// allocates nothing and takes bounded time. What a controller's `wrench` is.
#[derive(Debug, Clone)]
pub struct DynWrench {
    arm: DynArm,
    at: Point,
    damping: Damping,
    frame: Frame,
    tare: [f64; 6],
    warm: WarmStart,
    /// The last estimate with its tare, and the tare-free force then torque.
    last: Option<(Wrench, [f64; 6])>,
}

impl DynWrench {
    /// A sensor at `at` of `arm`, in `frame`, with `damping` (checked), no tare.
    pub fn new(arm: &DynArm, at: Point, damping: Damping, frame: Frame) -> Result<Self, Error> {
        check_damping(&damping)?;
        // The point is checked against the arm now, not at the first sample.
        let mut j = [0.0; 6 * crate::dof::MAX_DOF];
        let zeros = [0.0; crate::dof::MAX_DOF];
        arm.point_jacobian(&zeros[..arm.dof()], &at, &mut j[..6 * arm.dof()])?;
        Ok(Self {
            arm: arm.clone(),
            at,
            damping,
            frame,
            tare: [0.0; 6],
            warm: WarmStart::default(),
            last: None,
        })
    }

    /// The wrench whose joint torque is `tau_ext` at `q` (`dof` values each), less the tare.
    /// An error (a NaN, a wrong length) leaves the last estimate as it was.
    pub fn step(&mut self, q: &[f64], tau_ext: &[f64]) -> Result<&Wrench, Error> {
        let w = Self::estimate(
            &self.arm,
            q,
            &self.at,
            tau_ext,
            &self.damping,
            self.frame,
            &self.tare,
            &mut self.warm,
        )?;
        let mut raw = w.as_vector();
        raw += nalgebra::Vector6::from_column_slice(&self.tare);
        let last = self.last.insert((w, raw.into()));
        Ok(&last.0)
    }

    /// The last estimate (`None` before the first good sample or after [`DynWrench::reset`]).
    pub fn last(&self) -> Option<&Wrench> {
        self.last.as_ref().map(|(w, _)| w)
    }

    /// Zeroes the sensor at the last sample (as a force/torque sensor is zeroed at a pose):
    /// from the next sample on, that wrench is subtracted. `false` (and nothing changes) before
    /// a first sample.
    pub fn tare(&mut self) -> bool {
        match &mut self.last {
            None => false,
            Some((w, raw)) => {
                self.tare = *raw;
                let zero = nalgebra::Vector3::zeros();
                (w.force, w.torque) = (zero, zero);
                true
            }
        }
    }

    /// Sets the tare (force then torque, in the sensor's frame) \[N, N m\].
    pub fn set_tare(&mut self, tare: [f64; 6]) -> Result<(), Error> {
        if !tare.iter().all(|x| x.is_finite()) {
            return Err(Error::NotFinite { name: "tare" });
        }
        self.tare = tare;
        Ok(())
    }

    /// The tare subtracted (force then torque).
    pub fn tare_value(&self) -> [f64; 6] {
        self.tare
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.arm.dof()
    }

    /// The point.
    pub fn point(&self) -> &Point {
        &self.at
    }

    /// The frame the wrench is given in.
    pub fn frame(&self) -> Frame {
        self.frame
    }

    /// Forgets the last estimate and the warm start (the tare stays).
    pub fn reset(&mut self) {
        self.last = None;
        self.warm = WarmStart::default();
    }

    #[allow(clippy::too_many_arguments)]
    fn estimate(
        arm: &DynArm,
        q: &[f64],
        at: &Point,
        tau_ext: &[f64],
        damping: &Damping,
        frame: Frame,
        tare: &[f64; 6],
        warm: &mut WarmStart,
    ) -> Result<Wrench, Error> {
        with_arm!(arm, model, N => {
            let (q, tau) = (vector::<N>("q", q)?, vector::<N>("tau_ext", tau_ext)?);
            if !q.iter().all(|x| x.is_finite()) {
                return Err(Error::NotFinite { name: "q" });
            }
            if !tau.iter().all(|x| x.is_finite()) {
                return Err(Error::NotFinite { name: "tau_ext" });
            }
            let jac = Points::<N>::jacobian(model, &q, at)?;
            let tare = nalgebra::Vector6::from_column_slice(tare);
            Wrench::tracked(&jac, &tau, damping, frame, &tare, warm)
                .ok_or(Error::NotFinite { name: "tau_ext" })
        })
    }
}

/// A model whose bodies have a geometry (a chain's; the paper's SCARA model has none).
trait Points<const N: usize> {
    fn jacobian(&self, _q: &Vector<N>, _at: &Point) -> Result<PointJacobian<N>, Error> {
        Err(Error::UnknownName {
            name: "arm",
            expected: "a serial chain for a point's Jacobian (the paper's SCARA model has no \
                       geometry; open models/scara.urdf)",
        })
    }
}

impl Points<2> for Scara {}

impl<const N: usize> Points<N> for Chain<N> {
    fn jacobian(&self, q: &Vector<N>, at: &Point) -> Result<PointJacobian<N>, Error> {
        if at.body >= N {
            return Err(Error::DimensionMismatch {
                name: "body",
                expected: N,
                got: at.body,
            });
        }
        if !at.offset.iter().all(|x| x.is_finite()) {
            return Err(Error::NotFinite { name: "offset" });
        }
        if !at.axes.iter().all(|x| x.is_finite()) {
            return Err(Error::NotFinite { name: "axes" });
        }
        let offset = nalgebra::Vector3::from(at.offset);
        let mut jac = self.point_jacobian(q, at.body, &offset);
        jac.rotation *= nalgebra::Matrix3::from_row_slice(&at.axes);
        Ok(jac)
    }
}

/// Hand guiding on a [`DynArm`] ([`crate::guiding`]): the admittance's joint reference at run
/// time, the tool's Jacobian taken at the reference's pose. Built once (this copies the arm);
/// [`DynGuide::step`] allocates nothing and takes bounded time.
#[derive(Debug, Clone)]
pub struct DynGuide {
    arm: DynArm,
    at: Point,
    params: crate::guiding::Admittance,
    twist: nalgebra::Vector6<f64>,
    warm: WarmStart,
    q: [f64; crate::dof::MAX_DOF],
    qd: [f64; crate::dof::MAX_DOF],
    qdd: [f64; crate::dof::MAX_DOF],
}

impl DynGuide {
    /// Guides the tool `at` of `arm` from the pose `q` (parameters and pose checked).
    pub fn new(
        arm: &DynArm,
        at: Point,
        params: crate::guiding::Admittance,
        q: &[f64],
    ) -> Result<Self, Error> {
        params.check()?;
        let n = arm.dof();
        let mut j = [0.0; 6 * crate::dof::MAX_DOF];
        check_len("q", q, n)?;
        arm.point_jacobian(q, &at, &mut j[..6 * n])?;
        let mut g = Self {
            arm: arm.clone(),
            at,
            params,
            twist: nalgebra::Vector6::zeros(),
            warm: WarmStart::default(),
            q: [0.0; crate::dof::MAX_DOF],
            qd: [0.0; crate::dof::MAX_DOF],
            qdd: [0.0; crate::dof::MAX_DOF],
        };
        g.hold(q)?;
        Ok(g)
    }

    /// Holds the pose `q`, the tool at rest.
    pub fn hold(&mut self, q: &[f64]) -> Result<(), Error> {
        let n = self.arm.dof();
        check_len("q", q, n)?;
        if !q.iter().all(|x| x.is_finite()) {
            return Err(Error::NotFinite { name: "q" });
        }
        self.q[..n].copy_from_slice(q);
        self.qd = [0.0; crate::dof::MAX_DOF];
        self.qdd = [0.0; crate::dof::MAX_DOF];
        self.twist = nalgebra::Vector6::zeros();
        Ok(())
    }

    /// One sample of [`crate::guiding::Guide::step`] under `wrench` (force then moment at the
    /// tool, world axes) held over `dt` [s].
    pub fn step(&mut self, wrench: &[f64; 6], dt: f64) -> Result<(), Error> {
        let wrench = nalgebra::Vector6::from_column_slice(wrench);
        with_arm!(&self.arm, model, N => {
            let q = Vector::<N>::from_column_slice(&self.q[..N]);
            let jac = Points::<N>::jacobian(model, &q, &self.at)?;
            let mut g = crate::guiding::Guide::<N> {
                params: self.params,
                twist: self.twist,
                reference: crate::signal::Reference {
                    q,
                    qd: Vector::<N>::from_column_slice(&self.qd[..N]),
                    qdd: Vector::<N>::from_column_slice(&self.qdd[..N]),
                },
                warm: self.warm,
            };
            let r = g.step(&jac, &wrench, dt);
            self.q[..N].copy_from_slice(r.q.as_slice());
            self.qd[..N].copy_from_slice(r.qd.as_slice());
            self.qdd[..N].copy_from_slice(r.qdd.as_slice());
            self.twist = g.twist;
            self.warm = g.warm;
            Ok(())
        })
    }

    /// The joint reference: position, velocity, acceleration (`dof` values each).
    pub fn reference(&self) -> (&[f64], &[f64], &[f64]) {
        let n = self.arm.dof();
        (&self.q[..n], &self.qd[..n], &self.qdd[..n])
    }

    /// The commanded tool twist (linear then angular, world).
    pub fn twist(&self) -> [f64; 6] {
        self.twist.into()
    }

    /// The parameters.
    pub fn params(&self) -> &crate::guiding::Admittance {
        &self.params
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.arm.dof()
    }
}
