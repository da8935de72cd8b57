//! A scenario's runs built once: every listed controller's typed plant, loop and pair for the
//! arm's `N` and scalar ([`Runner`]), so that running one only simulates.

use super::*;

/// The plant and reference of a scenario's runs, for an arm of `N` joints (shared by its
/// controllers).
struct Setup<P, const N: usize> {
    plant: Plant<P, N>,
    reference: Trajectory<N>,
}

/// A per-joint list of the spec as a vector (its length was checked against the arm's).
fn vector<const N: usize>(v: &[f64]) -> Vector<N> {
    Vector::<N>::from_column_slice(v)
}

/// One controller of a scenario with every typed part built: running it only simulates.
pub(super) trait Runner: Send + Sync + std::any::Any {
    fn run(&self, progress: &(dyn Fn(u64) + Sync)) -> Result<Trace, Stopped>;

    /// This run and `others` (runs of the same kind at other grid points) stepped in lockstep
    /// ([`simulate::sampled_lanes`]), this one first; `None` if they cannot be (another type of
    /// arm or scalar, continuous time, another timing, a number of lanes not provided).
    fn run_lanes(
        &self,
        others: &[&dyn Runner],
        progress: &(dyn Fn(u64) + Sync),
    ) -> Option<Vec<Result<Trace, Stopped>>>;
}

/// How a composed pair is executed: integrated with the plant, or sampled.
#[derive(Clone, Copy)]
enum Execution<const N: usize, T> {
    Continuous(ContinuousTiming),
    Sampled(LoopOptions<N, T>, SensorModel, SampledTiming),
}

/// A composed loop, ready to simulate.
enum Loop<E, C, const N: usize, T> {
    Continuous(ContinuousLoop<E, C>, ContinuousTiming),
    Sampled(SampledLoop<E, C, N, T>, SensorModel, SampledTiming),
}

struct Built<P, R, E, C, T, const N: usize> {
    setup: Arc<Setup<P, N>>,
    model: R,
    control: Loop<E, C, N, T>,
}

impl<P, R, E, C, T, const N: usize> Runner for Built<P, R, E, C, T, N>
where
    P: RobotModel<N> + 'static,
    T: Real,
    R: RobotModel<N, T> + 'static,
    E: Estimator<N, T> + 'static,
    C: Controller<N, T> + 'static,
{
    fn run(&self, progress: &(dyn Fn(u64) + Sync)) -> Result<Trace, Stopped> {
        let s = &*self.setup;
        match &self.control {
            Loop::Continuous(control, timing) => simulate::continuous(
                &s.plant,
                &self.model,
                control,
                &s.reference,
                *timing,
                progress,
            ),
            Loop::Sampled(control, sensor, timing) => simulate::sampled(
                &s.plant,
                &self.model,
                control,
                *sensor,
                &s.reference,
                *timing,
                progress,
            ),
        }
    }

    fn run_lanes(
        &self,
        others: &[&dyn Runner],
        progress: &(dyn Fn(u64) + Sync),
    ) -> Option<Vec<Result<Trace, Stopped>>> {
        let mut built = vec![self];
        for o in others {
            built.push((*o as &dyn std::any::Any).downcast_ref::<Self>()?);
        }
        let Loop::Sampled(_, _, timing) = &self.control else {
            return None;
        };
        let mut lanes = Vec::with_capacity(built.len());
        for b in &built {
            match &b.control {
                Loop::Sampled(control, sensor, t) if t == timing => lanes.push(simulate::Lane {
                    plant: &b.setup.plant,
                    model: &b.model,
                    control,
                    sensor: *sensor,
                    reference: &b.setup.reference,
                }),
                _ => return None,
            }
        }
        fn together<P, R, E, C, T, const N: usize, const L: usize>(
            lanes: Vec<simulate::Lane<'_, P, R, E, C, T, N>>,
            timing: SampledTiming,
            progress: &(dyn Fn(u64) + Sync),
        ) -> Option<Vec<Result<Trace, Stopped>>>
        where
            P: RobotModel<N>,
            T: Real,
            R: RobotModel<N, T>,
            E: Estimator<N, T>,
            C: Controller<N, T>,
        {
            let lanes: [_; L] = lanes.try_into().ok()?;
            simulate::sampled_lanes(lanes, timing, progress)
        }
        match lanes.len() {
            2 => together::<_, _, _, _, _, N, 2>(lanes, *timing, progress),
            3 => together::<_, _, _, _, _, N, 3>(lanes, *timing, progress),
            4 => together::<_, _, _, _, _, N, 4>(lanes, *timing, progress),
            _ => None,
        }
    }
}

/// Receives a composed pair and builds its [`Runner`].
struct Builder<'a, P, R, T, const N: usize> {
    setup: &'a Arc<Setup<P, N>>,
    model: &'a R,
    execution: Execution<N, T>,
}

impl<P, R, T, const N: usize> Compose<N, T> for Builder<'_, P, R, T, N>
where
    P: RobotModel<N> + 'static,
    T: Real,
    R: RobotModel<N, T> + Clone + 'static,
{
    type Output = Arc<dyn Runner>;

    fn pair<E, C>(self, estimator: E, controller: C) -> Arc<dyn Runner>
    where
        E: Estimator<N, T> + 'static,
        C: Controller<N, T> + 'static,
    {
        let control = match self.execution {
            Execution::Continuous(t) => {
                Loop::Continuous(ContinuousLoop::new(estimator, controller), t)
            }
            Execution::Sampled(options, sensor, t) => Loop::Sampled(
                SampledLoop::with_options(estimator, controller, options),
                sensor,
                t,
            ),
        };
        Arc::new(Built {
            setup: Arc::clone(self.setup),
            model: self.model.clone(),
            control,
        })
    }
}

/// Every kind's runner, indexed by [`Kind::index`].
#[derive(Clone)]
pub(super) struct Runners(pub(super) Vec<Arc<dyn Runner>>);

impl fmt::Debug for Runners {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Runners({})", self.0.len())
    }
}

/// Builds every kind's runner from the validated spec: the arm's models for its `N` and the
/// chosen scalar, the gains and the loop options, each refused value naming its field.
pub(super) fn build(check: &Check, spec: &Spec) -> Result<Vec<Arc<dyn Runner>>, ScenarioError> {
    let f32_model = |e: String| check.fail("execution.scalar", e);
    match &spec.arm {
        Arm::Scara { plant, controller } => {
            let setup = setup::<2, _>(spec, *plant);
            match spec.scalar {
                ScalarName::F64 => runners(check, spec, &setup, controller),
                ScalarName::F32 => {
                    let model = Scara::<f32>::new(controller.params(), controller.coriolis_form())
                        .map_err(|e| f32_model(e.to_string()))?;
                    runners(check, spec, &setup, &model)
                }
            }
        }
        Arm::Urdf {
            plant,
            controller,
            gravity,
            plant_scale,
            controller_scale,
            ..
        } => with_dof!(plant.dof(), N => {
            // The plant's chain is rigid bodies and rotor inertia, its friction the scenario's
            // `plant.friction`; the controllers' model also has the file's friction, as known.
            let scaled = |c: Result<usde_core::model::Chain<N>, usde_urdf::UrdfError>, field: &str, scale: f64| {
                c.map(|c| c.with_last_mass_scaled(scale))
                    .map_err(|e| check.fail(field, e.to_string()))
            };
            let setup = setup::<N, _>(spec, scaled(plant.chain::<N>(*gravity), "plant.urdf", *plant_scale)?);
            let model = scaled(controller.model::<N>(*gravity), "controller_model", *controller_scale)?;
            // A viscous friction beyond K is capped at it, as a controller does
            // ([`Scenario::friction_clamps`] names the joints).
            let model = model.with_viscous_at_most(&core::array::from_fn(|j| spec.k_s[j]));
            match spec.scalar {
                ScalarName::F64 => runners(check, spec, &setup, &model),
                ScalarName::F32 => {
                    let model = model.cast::<f32>().map_err(|e| f32_model(e.to_string()))?;
                    runners(check, spec, &setup, &model)
                }
            }
        }, Err(check.fail(
            "plant.urdf",
            format!("{} moving joints; 1 to {MAX_DOF} are supported", plant.dof()),
        ))),
    }
}

/// The plant and reference for `N` joints (the spec's lists have `N` entries).
fn setup<const N: usize, P: RobotModel<N>>(s: &Spec, model: P) -> Arc<Setup<P, N>> {
    Arc::new(Setup {
        plant: Plant {
            model,
            friction: s.friction.as_ref().map(|f| Friction {
                ell: f.ell,
                zeta: vector(&f.zeta),
                psi: vector(&f.psi),
                sign: f.sign,
            }),
            additive: s
                .additive
                .iter()
                .map(|a| match a {
                    AdditiveSpec::Sine {
                        amplitude,
                        frequency,
                    } => Additive::Sine {
                        amplitude: vector(amplitude),
                        frequency: *frequency,
                    },
                    AdditiveSpec::Constant { value } => Additive::Constant {
                        value: vector(value),
                    },
                })
                .collect(),
            torque_limits: s.torque_limits.as_deref().map(vector),
        },
        reference: match &s.reference {
            ReferenceSpec::Sine { amplitude, omega } => Trajectory::Sine {
                amplitude: vector(amplitude),
                omega: *omega,
            },
            ReferenceSpec::Step {
                target,
                start,
                smoothing,
            } => Trajectory::Step {
                target: vector(target),
                start: *start,
                smoothing: *smoothing,
            },
        },
    })
}

/// The gains and loop options in the scalar `T`, then every kind composed with them.
fn runners<P, R, T, const N: usize>(
    check: &Check,
    s: &Spec,
    setup: &Arc<Setup<P, N>>,
    model: &R,
) -> Result<Vec<Arc<dyn Runner>>, ScenarioError>
where
    P: RobotModel<N> + 'static,
    T: Real,
    R: RobotModel<N, T> + Clone + 'static,
{
    let core = |field: &str, e: usde_core::error::Error| check.fail(field, e.to_string());
    let diagonal = |v: &[f64]| Matrix::<N, T>::from_diagonal(&vector::<N>(v).map(T::of));
    let gains = Gains::new(
        T::of(s.k),
        diagonal(&s.k_s),
        diagonal(&s.eta),
        T::of(s.ndo.sigma()),
        s.ndo.scheme(),
    )
    .map_err(|e| {
        let field = match e.name() {
            "K" => "gains.K",
            "eta" => "gains.eta",
            "sigma" => "gains.sigma",
            _ => "gains.k",
        };
        core(field, e)
    })?;
    let execution = match s.timing {
        Timing::Continuous(timing) => Execution::Continuous(timing),
        Timing::Sampled(period, timing) => {
            let mut sensor = s.sensor;
            let mut options =
                LoopOptions::new(T::of(period)).map_err(|e| core("execution.period", e))?;
            if let (Some(limits), FeedbackName::Applied) = (&setup.plant.torque_limits, s.feedback)
            {
                options = options
                    .with_torque_limits(limits.map(T::of))
                    .map_err(|e| core("execution.torque_limits", e))?;
                sensor.applied_torque = true;
            }
            let options = options
                .with_velocity(match sensor.loop_velocity() {
                    control_loop::Velocity::Measured => control_loop::Velocity::Measured,
                    control_loop::Velocity::FromPosition { filter } => {
                        control_loop::Velocity::FromPosition {
                            filter: T::of(filter),
                        }
                    }
                })
                .map_err(|e| core("sensor.velocity_filter", e))?;
            Execution::Sampled(options, sensor, timing)
        }
    };
    Ok(Kind::ALL
        .iter()
        .map(|kind| {
            kind.compose(
                &gains,
                Builder {
                    setup,
                    model,
                    execution,
                },
            )
        })
        .collect())
}
