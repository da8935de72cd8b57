//! The command line of `usde`: its subcommands and flags (clap), and the parsers of their
//! values. In the library so that the fuzz target parses exactly what the binary parses.

use std::path::PathBuf;

use clap::builder::TypedValueParser;
use clap::{Parser, Subcommand};
use usde_core::compose::{defaults, Kind};

/// Motion control of robot arms with partly unknown dynamics: the USDE and MUDE of Na et al.,
/// the NDO, the generalized momentum observer and PD, on simulated arms.
#[derive(Debug, Parser)]
#[command(name = "usde", version, about)]
pub struct Cli {
    /// The subcommand.
    #[command(subcommand)]
    pub command: Command,
}

/// The most one controller's run may cost; a scenario beyond it is refused before it starts.
#[derive(Debug, clap::Args)]
pub struct BudgetArgs {
    /// Plant integration steps per controller.
    #[arg(long, value_name = "N", default_value_t = usde_sim::Budget::default().steps)]
    pub max_steps: f64,
    /// Recorded output samples per controller.
    #[arg(long, value_name = "N", default_value_t = usde_sim::Budget::default().samples)]
    pub max_samples: f64,
}

impl BudgetArgs {
    /// The budget these flags set.
    pub fn budget(&self) -> usde_sim::Budget {
        usde_sim::Budget {
            steps: self.max_steps,
            samples: self.max_samples,
        }
    }
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run the shipped scenarios (paper-sim, paper-exp-sine, paper-exp-step, and the arms with
    /// gravity: gravity-2r, gravity-puma560, gravity-panda, gravity-panda-payload, and a drive
    /// that saturates: saturation-step) and write
    /// CSVs, metrics.json, metrics.md and the figures (SVG and PNG) into DIR.
    Reproduce {
        /// Output folder; created if missing. Nothing is left half-written if a run fails.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        #[command(flatten)]
        output: OutputArgs,
        #[command(flatten)]
        budget: BudgetArgs,
    },
    /// Run scenario files and write their outputs into DIR (one folder per scenario, one
    /// metrics.json and metrics.md for all).
    Run {
        /// Scenarios in TOML (see scenarios/ for examples).
        #[arg(value_name = "FILE.toml", required = true)]
        files: Vec<PathBuf>,
        /// Output folder; created if missing.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// Refuse a scenario whose URDF has an implausible inertia or lock (a warning otherwise).
        #[arg(long)]
        strict: bool,
        #[command(flatten)]
        output: OutputArgs,
        #[command(flatten)]
        budget: BudgetArgs,
    },
    /// Print M, the Christoffel C, g, Mdot and the inverse-dynamics tau of a URDF arm at one
    /// state, as JSON (SI units, joints root to tip, named in "joints"; the chain used in
    /// "chain").
    Dynamics {
        /// The robot, in URDF. A tree is fine: the arm is the path from --root to --tip, and
        /// every other joint is held (see --lock) with its links carried.
        #[arg(long, value_name = "FILE")]
        urdf: PathBuf,
        #[command(flatten)]
        chain: ChainArgs,
        /// Joint positions, separated by commas or spaces [rad or m].
        #[arg(long, value_name = "LIST", allow_hyphen_values = true, value_parser = numbers)]
        q: Numbers,
        /// Joint velocities, as --q; zero when absent [rad/s or m/s].
        #[arg(long, value_name = "LIST", allow_hyphen_values = true, value_parser = numbers)]
        qd: Option<Numbers>,
        /// Joint accelerations for tau, as --q; zero when absent.
        #[arg(long, value_name = "LIST", allow_hyphen_values = true, value_parser = numbers)]
        qdd: Option<Numbers>,
        #[command(flatten)]
        gravity: GravityArgs,
    },
    /// Run a scenario over the grid of some of its numeric fields (times noise seeds), on all
    /// cores, and write one tidy table (sweep.csv and sweep.parquet: a row per run, controller
    /// and joint, with every swept value and metric) and a figure per swept field into DIR. Ctrl-C stops
    /// starting runs and writes the table of the finished ones.
    Sweep {
        /// The scenario (TOML).
        #[arg(value_name = "FILE.toml")]
        scenario: PathBuf,
        /// A field and its values: PATH=V1,V2,..., PATH=lin:LO:HI:N or PATH=log:LO:HI:N, with
        /// PATH the field's TOML path (gains.k, sensor.noise_std, gains.K[1],
        /// plant.disturbance[0].frequency); repeatable (the grid is their product).
        #[arg(long = "set", value_name = "PATH=VALUES", required = true, value_parser = usde_sim::sweep::parse_axis)]
        axes: Vec<usde_sim::sweep::Axis>,
        /// Run every grid point with sensor seeds 0..N (the scenario needs a [sensor]).
        #[arg(long, value_name = "N")]
        seeds: Option<u64>,
        /// Output folder; created if missing.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        #[command(flatten)]
        budget: BudgetArgs,
    },
    /// Choose one numeric field (the filter constant k, say) by a bounded one-dimensional
    /// minimization (Brent's method, argmin): the objective is one controller's tracking RMSE
    /// (mean over the joints), plus --chatter-weight times its torque chatter. Prints the
    /// choice and draws the trade-off (tracking error, estimation error, chatter) into DIR.
    Tune {
        /// The scenario (TOML).
        #[arg(value_name = "FILE.toml")]
        scenario: PathBuf,
        /// The field's TOML path (gains.k, gains.sigma, ...).
        #[arg(long, value_name = "PATH")]
        param: String,
        /// The interval searched, LO..HI (log scale when both are positive).
        #[arg(long, value_name = "LO..HI", allow_hyphen_values = true)]
        range: String,
        /// The controller whose runs are scored (the scenario must list it).
        #[arg(long, default_value = "usde", value_parser = kind())]
        controller: Kind,
        /// Weight of the torque chatter (RMS of the torque's change between samples over
        /// [1 s, end], mean over joints) in the objective [rad per N m].
        #[arg(long, default_value_t = 0.0, value_name = "W")]
        chatter_weight: f64,
        /// The tracking error minimized: over the last half of the run (`late`, where `k`
        /// matters; the start-up transient flattens the whole-run one) or the whole run.
        #[arg(long, value_enum, default_value = "late")]
        objective: TuneObjective,
        /// A flat objective's rule: the choice is the value of least chatter among those within
        /// this fraction of the best objective (0: the best itself).
        #[arg(long, default_value_t = 0.01, value_name = "FRACTION")]
        flat_tolerance: f64,
        /// Score every value by the mean over sensor seeds 0..N (the scenario needs a
        /// [sensor]); N times the runs.
        #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..=10_000))]
        seeds: Option<u64>,
        /// Output folder; created if missing.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        #[command(flatten)]
        budget: BudgetArgs,
    },
    /// Estimate eps (USDE) or d (MUDE, GMO, NDO) from a recorded log, without closing a loop:
    /// the log's samples go through the same real-time step a drive runs, with each interval's
    /// torque as the applied torque. Writes estimate.csv, the figure estimate.svg/png and, with
    /// --threshold, intervals.csv into DIR.
    Estimate(EstimateArgs),
    /// Detect collisions along a log: the residual of an estimator of the disturbance (the
    /// GMO's by default) against a band per joint, static (--threshold) or calibrated from a
    /// contact-free log (--calibrate: its largest residual, or with --scheduled a band that
    /// widens with |q'| and |tau|, times --margin); a contact after --min-duration above the band,
    /// ended after as long below --release of it; isolated to the last joint that exceeded.
    /// Writes events.csv, detect.json, detect.md and the figure detect.svg/png into DIR.
    Detect {
        #[command(flatten)]
        arm: ArmArgs,
        /// The log, read as for `usde estimate`: one file (text or a bag), or one loop's files
        /// as a.csv+b.csv (or --log repeated); a suffix @LAYOUT.toml gives it its own layout.
        #[arg(long, value_name = "LOG", required = true)]
        log: Vec<String>,
        /// The logs' layout (a log's own @LAYOUT.toml replaces it for that log).
        #[command(flatten)]
        layout: LayoutArgs,
        /// The estimator whose residual is checked: gmo, mude, ndo (d_hat) or usde (its
        /// external torque eps_hat + H_f, eq. 4: H of the model through the USDE's filter).
        #[arg(long, default_value_t = usde_sim::study::Detection::default().estimator.kind, value_parser = kind())]
        estimator: Kind,
        #[command(flatten)]
        filter: FilterArgs,
        /// Static thresholds [N m or N]: one per joint, or one for every joint (libfranka's:
        /// 20,20,18,18,16,14,12).
        #[arg(long, value_name = "LIST", value_parser = numbers, conflicts_with = "calibrate", required_unless_present = "calibrate")]
        threshold: Option<Numbers>,
        /// A contact-free log to calibrate the thresholds on, read as --log is (a.csv+b.csv for
        /// one loop's files, @LAYOUT.toml for its own layout); repeat it for several
        /// experiments, calibrated as one (the band covers them all).
        #[arg(long, value_name = "LOG")]
        calibrate: Vec<String>,
        /// Calibrate a band scheduled on |q'| and |tau| instead of one number per joint.
        #[arg(long, requires = "calibrate")]
        scheduled: bool,
        /// The calibrated band over what the contact-free log reached (1.5: 50 % above).
        #[arg(long, default_value_t = usde_sim::study::MARGIN, requires = "calibrate")]
        margin: f64,
        /// How long a joint must stay above its band for a contact, and every joint below the
        /// release level for its end [s].
        #[arg(long, default_value_t = usde_sim::study::Detection::default().min_duration, allow_hyphen_values = true)]
        min_duration: f64,
        /// The fraction of the band a contact ends below (hysteresis), in (0, 1]. With a
        /// calibrated band, keep it above 1/margin (what contact-free motion reaches).
        #[arg(long, default_value_t = usde_sim::study::Detection::default().release, allow_hyphen_values = true)]
        release: f64,
        /// The estimator's start-up left out of the calibration and the detection [s].
        #[arg(long, default_value_t = usde_sim::study::Detection::default().settle, allow_hyphen_values = true)]
        settle: f64,
        #[command(flatten)]
        wrench: WrenchArgs,
        /// Output folder; created if missing. Nothing is left half-written on an error.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
    },
    /// Identify the arm's dynamic parameters from its logs, without acceleration: every body's
    /// mass, centre of mass and inertia, and each joint's rotor inertia and viscous and
    /// Coulomb friction, from t, q, q' (or q alone) and tau, by the USDE's filter applied to the
    /// momentum regressor. Writes identified.urdf (the input file with the
    /// model replaced), identify.json, identify.md and the figure validation.svg/png into DIR.
    Identify {
        #[command(flatten)]
        arm: ArmArgs,
        /// A log to identify from (repeatable: several experiments). Read as for `usde estimate`
        /// (text in any layout, or a ROS 2 bag); a log that a robot wrote as one file per
        /// signal is given as `q.csv+tau.csv`. Without velocity columns, q' is the central
        /// difference of q.
        #[arg(long = "log", value_name = "LOG", required = true)]
        logs: Vec<String>,
        /// A held-out log to check the model on (repeatable); without one, the errors are
        /// reported on the training logs.
        #[arg(long, value_name = "LOG")]
        validate: Vec<String>,
        #[command(flatten)]
        layout: LayoutArgs,
        /// The filter constant k [s] applied to both sides of the regression (0: none); larger
        /// attenuates the encoder and velocity noise in the regressor (see docs/identify.md).
        #[arg(long, default_value_t = usde_sim::identify::DEFAULT_K, allow_hyphen_values = true)]
        k: f64,
        /// Hold the rotor inertias at the URDF's values (0 without a Drake transmission).
        #[arg(long)]
        no_armature: bool,
        /// Hold the friction at the URDF's <dynamics damping friction>.
        #[arg(long)]
        no_friction: bool,
        /// The velocity v_c of the Coulomb term f_c tanh(q'/v_c) [rad/s or m/s].
        #[arg(long, default_value_t = usde_sim::identify::Options::default().coulomb_velocity, allow_hyphen_values = true)]
        coulomb_velocity: f64,
        /// Output folder; created if missing. Nothing is left half-written on an error.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
    },
    /// Time a controller on this machine as a drive would run it: a thread at a fixed rate
    /// (SCHED_FIFO and locked memory when permitted), absolute-time sleeps, the step's own cost
    /// apart from the machine's wake-up latency and period (p50 to p99.99 and max), overruns of
    /// a budget and allocations per tick; writes rt-bench.json, rt-bench.md and a histogram
    /// figure (SVG and PNG) into DIR.
    RtBench {
        #[command(flatten)]
        arm: ArmArgs,
        /// The estimator and its controller: usde (with (15)), mude, ndo, gmo (with (23)) or pd.
        #[arg(long, default_value = "usde", value_parser = kind())]
        estimator: Kind,
        /// Ticks per second [Hz].
        #[arg(long, default_value_t = 1000.0)]
        rate: f64,
        /// Recorded ticks (600,000 is ten minutes at 1 kHz).
        #[arg(long, default_value_t = 600_000)]
        ticks: usize,
        /// Ticks run first and not recorded.
        #[arg(long, default_value_t = 1000)]
        warmup: usize,
        /// A tick overruns when its torque is out later than this after its deadline [s];
        /// default: one period.
        #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
        budget: Option<f64>,
        /// The SCHED_FIFO priority to ask for (1 to 99).
        #[arg(long, default_value_t = 80)]
        priority: i32,
        /// Ask for no real-time policy and no locked memory (what an unprivileged program gets).
        #[arg(long)]
        no_rt: bool,
        /// Pin the benchmark's thread to this CPU.
        #[arg(long, value_name = "N")]
        cpu: Option<usize>,
        /// Wake this long before each deadline and busy-wait to it [s] (keeps the core out of
        /// idle states and its caches warm, at the price of the CPU time spun).
        #[arg(long, value_name = "SECONDS", default_value_t = 0.0)]
        spin: f64,
        /// Output folder; created if missing. Nothing is left half-written on an error.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
    },
}

/// What `usde estimate` is asked: the arm, the log and its layout, the estimator, a threshold,
/// the output folder.
#[derive(Debug, clap::Args)]
pub struct EstimateArgs {
    #[command(flatten)]
    pub arm: ArmArgs,
    /// The log: delimited text (the delimiter is sniffed), by default with a header and
    /// columns t [s], q1..qn, tau1..taun (the torque applied until the next row) and
    /// optionally dq1..dqn or qd1..qdn; another layout with --columns or --layout. Or a
    /// ROS 2 bag (MCAP) of sensor_msgs/msg/JointState, joints matched by name. Repeat it for a
    /// robot that writes one text file per signal: they are joined on their time column.
    #[arg(long, value_name = "LOG", required = true)]
    pub log: Vec<PathBuf>,
    #[command(flatten)]
    pub layout: LayoutArgs,
    /// The estimator.
    #[arg(long, value_parser = kind())]
    pub estimator: Kind,
    #[command(flatten)]
    pub filter: FilterArgs,
    /// Mark the intervals where |estimate| of a joint exceeds this [N m or N] (contact or
    /// collision detection).
    #[arg(long, value_name = "VALUE")]
    pub threshold: Option<f64>,
    #[command(flatten)]
    pub wrench: WrenchArgs,
    /// Output folder; created if missing. Nothing is left half-written on an error.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

/// Gravity, for a URDF arm.
#[derive(Debug, clap::Args)]
pub struct GravityArgs {
    /// Gravity in the frame of the URDF's root link [m/s^2].
    #[arg(
        long,
        value_name = "LIST",
        allow_hyphen_values = true,
        value_parser = numbers,
        default_value = "0,0,-9.81"
    )]
    pub gravity: Numbers,
}

/// A log's layout, for `estimate`, `detect` and `identify`: in one line or as a file.
#[derive(Debug, clap::Args)]
pub struct LayoutArgs {
    /// The log's own layout in one line: which columns hold what (a name, a pattern with
    /// `*` for the joint's number or name, a column number from 1 or a range `2..7`), the
    /// time's unit or a rate, scales and offsets, e.g.
    /// 't=stamp, t_unit=ns, q=pos_*, dq=vel_*, tau=cur_*, tau_scale=0.12'
    /// (keys: topic (a bag's), header, delimiter, t, t_unit, rate, q, dq, tau, q_scale,
    /// q_offset, dq_scale, dq_offset, tau_scale, tau_offset).
    #[arg(long, value_name = "SPEC", conflicts_with = "layout")]
    pub columns: Option<String>,
    /// The log's layout as a TOML file with the keys of --columns (lists for names, column
    /// numbers and per-joint scales).
    #[arg(long, value_name = "LAYOUT.toml")]
    pub layout: Option<PathBuf>,
}

/// An estimator's constants over a log, for `estimate` and `detect`.
#[derive(Debug, clap::Args)]
pub struct FilterArgs {
    /// Filter constant k [s] (USDE, MUDE; the GMO's K_O = I/k).
    #[arg(long, default_value_t = defaults::K)]
    pub k: f64,
    /// The NDO's sigma [1/s].
    #[arg(long, default_value_t = defaults::SIGMA)]
    pub sigma: f64,
    /// Differentiate the positions through a low-pass of this time constant [s] instead of
    /// reading velocities (a log without velocity columns needs it).
    #[arg(long, value_name = "SECONDS")]
    pub velocity_filter: Option<f64>,
}

impl FilterArgs {
    /// The estimator `kind` with these constants.
    pub fn estimator(&self, kind: Kind) -> usde_sim::study::Estimator {
        usde_sim::study::Estimator {
            kind,
            k: self.k,
            sigma: self.sigma,
            velocity_filter: self.velocity_filter,
        }
    }
}

/// The arm of `estimate` and `rt-bench`: the SCARA or a URDF file, the chain in it, gravity.
#[derive(Debug, clap::Args)]
pub struct ArmArgs {
    /// The arm: `scara` (the paper's, Table I) or a URDF file.
    #[arg(long, value_name = "scara|FILE")]
    pub arm: String,
    #[command(flatten)]
    pub chain: ChainArgs,
    #[command(flatten)]
    pub gravity: GravityArgs,
    /// Whether the URDF's <dynamics damping friction> is known friction of the controllers'
    /// model (which the MUDE, GMO, NDO and PD subtract): `auto` (the default) takes it only from
    /// a file `usde identify` wrote, since a published URDF's damping is a simulator hint, not a
    /// measurement; `use` takes it from any file; `ignore` never. What is used is checked against
    /// the loop: a viscous slope beyond the joint's K is scaled down to it, with a warning.
    #[arg(long, value_name = "WHICH", default_value = "auto", value_parser = urdf_friction())]
    pub urdf_friction: usde_urdf::UrdfFriction,
    /// The same as `--urdf-friction ignore`.
    #[arg(long)]
    pub ignore_urdf_friction: bool,
}

impl ArmArgs {
    /// The friction the model takes from the file (`--ignore-urdf-friction` wins).
    pub fn friction_source(&self) -> usde_urdf::UrdfFriction {
        if self.ignore_urdf_friction {
            usde_urdf::UrdfFriction::Ignore
        } else {
            self.urdf_friction
        }
    }
}

/// `auto`, `use` or `ignore`, as `usde_urdf::UrdfFriction` spells them.
fn urdf_friction() -> impl clap::builder::TypedValueParser<Value = usde_urdf::UrdfFriction> {
    clap::builder::PossibleValuesParser::new(usde_urdf::UrdfFriction::NAMES)
        .try_map(|s| s.parse::<usde_urdf::UrdfFriction>())
}

/// A kind (estimator and controller) by its name, as `usde_core::compose::Kind` spells it; the
/// help lists every kind with its summary, an unknown name gets the list.
pub fn kind() -> impl clap::builder::TypedValueParser<Value = Kind> {
    clap::builder::PossibleValuesParser::new(
        Kind::ALL.map(|k| clap::builder::PossibleValue::new(k.name()).help(k.summary())),
    )
    .try_map(|s| s.parse::<Kind>())
}

/// What `reproduce` and `run` draw.
#[derive(Debug, clap::Args)]
pub struct OutputArgs {
    /// Draw only these controllers in the figures (comma-separated: pd, ndo, usde, mude, gmo);
    /// every controller still runs and has its CSV and metrics.
    #[arg(long, value_name = "LIST", value_delimiter = ',', value_parser = kind())]
    pub controllers: Option<Vec<Kind>>,
    /// Write no figures (metrics.json and metrics.md are always written).
    #[arg(long)]
    pub no_figures: bool,
    /// Write no per-run CSVs.
    #[arg(long, conflicts_with_all = ["csv_every", "full_csv"])]
    pub no_csv: bool,
    /// Write a CSV row every SECONDS of simulated time (the first sample at or after each
    /// multiple, and the last); metrics and figures always use every sample.
    #[arg(long, value_name = "SECONDS", default_value_t = 0.02, allow_hyphen_values = true, value_parser = period, conflicts_with = "full_csv")]
    pub csv_every: f64,
    /// Write every output sample to the CSVs (bit for bit the run; large).
    #[arg(long)]
    pub full_csv: bool,
}

/// A positive, finite time [s].
pub fn period(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        Ok(_) => Err(format!(
            "`{text}` must be a positive, finite time in seconds"
        )),
        Err(_) => Err(format!("`{text}` is not a number")),
    }
}

/// Which arm of a URDF tree (the flags of `usde dynamics`).
#[derive(Debug, clap::Args)]
pub struct ChainArgs {
    /// The link the arm starts from; the file's root link when absent.
    #[arg(long, value_name = "LINK")]
    pub root: Option<String>,
    /// The link the arm ends at; needed when the tree has several ends of moving joints.
    #[arg(long, value_name = "LINK")]
    pub tip: Option<String>,
    /// Hold a joint off the arm (or on its path) at VALUE instead of 0 [rad or m]; repeatable.
    #[arg(long, value_name = "JOINT=VALUE", allow_hyphen_values = true, value_parser = usde_urdf::Selection::parse_lock)]
    pub lock: Vec<(String, f64)>,
    /// Refuse an implausible inertia or lock (a warning otherwise).
    #[arg(long)]
    pub strict: bool,
}

impl ChainArgs {
    /// The selection these flags make.
    pub fn selection(&self) -> usde_urdf::Selection {
        usde_urdf::Selection {
            root: self.root.clone(),
            tip: self.tip.clone(),
            lock: self.lock.clone(),
        }
    }
}

/// A list of numbers from one flag.
#[derive(Debug, Clone)]
pub struct Numbers(pub Vec<f64>);

/// Parses numbers separated by commas and/or spaces (`"0, -1.5, 2"` or `"0 -1.5 2"`).
pub fn numbers(text: &str) -> Result<Numbers, String> {
    text.split(|c: char| c == ',' || c.is_whitespace())
        .filter(|s| !s.is_empty())
        .map(|s| {
            s.parse::<f64>()
                .map_err(|_| format!("`{s}` is not a number"))
        })
        .collect::<Result<Vec<_>, _>>()
        .map(Numbers)
}

/// Which tracking error `usde tune` minimizes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum TuneObjective {
    /// The RMS of the tracking error over the last half of the run.
    Late,
    /// The RMS over the whole run (`rmse_e` of metrics.json).
    Whole,
}

/// Where a wrench is asked (`usde estimate`, `usde detect`).
#[derive(clap::Args, Debug, Clone, Default)]
pub struct WrenchArgs {
    /// Also give the wrench at this link of a URDF arm (a flange, a tool0), from the
    /// estimator's external torque: fx, fy, fz [N], tx, ty, tz [N m] (estimate: per row, with
    /// the Jacobian's smallest singular value there, 0 for a direction the arm cannot feel;
    /// detect: per contact, at its peak).
    #[arg(long, value_name = "LINK")]
    pub wrench_at: Option<String>,
    /// The tool centre point: an offset [m] in --wrench-at's link frame.
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true, value_parser = numbers, requires = "wrench_at")]
    pub tool_offset: Option<Numbers>,
    /// The wrench's axes: the root's (world) or the link's.
    #[arg(long, value_name = "FRAME", value_parser = ["world", "link"], default_value = "world", requires = "wrench_at")]
    pub wrench_frame: String,
}
