//! `usde rt-bench`'s engine: a controller ticked on a real-time thread at a fixed rate, and
//! what it measured.
//!
//! The thread asks for `SCHED_FIFO` and locked memory (`mlockall`) and says what it got; it
//! sleeps to absolute deadlines (`clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME)`), the way a
//! drive's control task does. Every tick it records, into buffers allocated before the first
//! tick:
//!
//! * the **wake-up latency**: when it woke minus the deadline it slept to (the machine's part:
//!   scheduler, timer, virtualization);
//! * the **period**: the time between two consecutive wake-ups;
//! * the **step's cost**: the time [`DynController::step`] took (the same call as the C ABI's
//!   `usde_controller_step` and Python's `Controller.step`, given the measured interval since
//!   the last wake-up as its `dt`), read by a pair of monotonic clock reads around it (their
//!   own cost, measured once, is reported beside it);
//! * the **allocations** the step made, counted by [`Counting`] (the binary's global
//!   allocator) on this thread only.
//!
//! A tick **overruns** its budget when its torque is out later than `budget` after its
//! deadline (latency plus step). When a tick ends past the next deadline, the deadlines that
//! went by are skipped and counted as missed, as a drive misses a cycle.
//!
//! The measured state follows a smooth reference with a small error (`q = q_d - 0.01 cos`):
//! there is no plant in the loop, so that what is timed is the controller alone.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicU64, Ordering};

use usde_core::dynamic::DynController;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

/// The system allocator, counting the allocations (and reallocations) made on each thread.
/// The binary installs it as its global allocator; the count costs one thread-local increment.
pub struct Counting;

// SAFETY: every call is forwarded to `System` unchanged; the counter is a const-initialized
// thread-local `Cell` (no allocation, no destructor), so counting cannot recurse.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        System.alloc(layout)
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count();
        System.alloc_zeroed(layout)
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        System.realloc(ptr, layout, new_size)
    }
}

fn count() {
    // `try_with`: during thread teardown the slot may be gone; such allocations are not ticks.
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

/// Allocations made so far on this thread (while [`Counting`] is the global allocator).
pub fn allocations() -> u64 {
    ALLOCATIONS.with(|c| c.get())
}

/// How to run the benchmark.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// Ticks per second \[Hz\].
    pub rate: f64,
    /// Recorded ticks.
    pub ticks: usize,
    /// Ticks run before recording starts (caches, branch predictors, page faults).
    pub warmup: usize,
    /// A tick overruns when its torque is out later than this after its deadline \[s\].
    pub budget: f64,
    /// `SCHED_FIFO` priority to ask for (1 to 99), or none to stay in the default policy.
    pub priority: Option<i32>,
    /// Lock the process's memory (`mlockall`).
    pub lock_memory: bool,
    /// Pin the thread to this CPU.
    pub cpu: Option<usize>,
    /// Wake this much before each deadline and busy-wait to it \[s\] (0: sleep to the
    /// deadline). Spinning keeps the core out of idle states and its caches warm, at the
    /// price of the CPU time spun.
    pub spin: f64,
}

/// The most ticks `--ticks` or `--warmup` may ask for (2.8 hours at 1 kHz; the records of that
/// many take 320 MB).
pub const MAX_TICKS: usize = 10_000_000;

/// The longest a benchmark may run [h].
pub const MAX_HOURS: f64 = 24.0;

impl Options {
    /// Checks the options, naming the flag at fault.
    pub fn check(&self) -> Result<(), String> {
        if !(self.rate.is_finite() && self.rate > 0.0 && self.rate <= 1e6) {
            return Err(format!(
                "--rate: must be positive and at most 1e6 Hz, got {}",
                self.rate
            ));
        }
        if self.ticks == 0 {
            return Err("--ticks: must be at least 1".into());
        }
        // Bounded before anything is sized by them: the records take 32 bytes a tick.
        for (flag, n) in [("--ticks", self.ticks), ("--warmup", self.warmup)] {
            if n > MAX_TICKS {
                return Err(format!("{flag}: at most {MAX_TICKS} ticks, got {n}"));
            }
        }
        let hours = (self.ticks + self.warmup) as f64 / self.rate / 3600.0;
        if hours > MAX_HOURS {
            return Err(format!(
                "--ticks, --warmup: {} ticks at {} Hz would run {hours:.1} h; at most {MAX_HOURS} h",
                self.ticks + self.warmup,
                self.rate
            ));
        }
        if !(self.budget.is_finite() && self.budget > 0.0) {
            return Err(format!(
                "--budget: must be positive and finite [s], got {}",
                self.budget
            ));
        }
        if !(self.spin.is_finite() && self.spin >= 0.0 && self.spin < 1.0 / self.rate) {
            return Err(format!(
                "--spin: must be at least 0 and less than one period ({} s), got {}",
                1.0 / self.rate,
                self.spin
            ));
        }
        if let Some(p) = self.priority {
            if !(1..=99).contains(&p) {
                return Err(format!("--priority: SCHED_FIFO takes 1 to 99, got {p}"));
            }
        }
        Ok(())
    }

    /// The period \[ns\].
    pub fn period_ns(&self) -> u64 {
        (1e9 / self.rate).round().max(1.0) as u64
    }
}

/// What the operating system granted the benchmark's thread: each `Err` says why not.
#[derive(Debug, Clone, PartialEq)]
pub struct Granted {
    /// `SCHED_FIFO` at the priority asked for, if asked.
    pub fifo: Option<Result<i32, String>>,
    /// `mlockall(MCL_CURRENT | MCL_FUTURE)`, if asked.
    pub locked: Option<Result<(), String>>,
    /// The CPU the thread was pinned to, if asked.
    pub cpu: Option<Result<usize, String>>,
}

/// The raw per-tick record of a run (recorded ticks only), in nanoseconds.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    /// The step's cost per tick.
    pub step: Vec<u64>,
    /// Wake-up latency per tick (woke minus deadline).
    pub latency: Vec<u64>,
    /// Time since the previous wake-up, per tick (the first recorded tick's from the last
    /// warm-up tick).
    pub period: Vec<u64>,
    /// Allocations made by each tick's step.
    pub allocations: Vec<u32>,
    /// Deadlines skipped because a tick ended past them.
    pub missed: u64,
    /// The cost of the clock reads around the step (the smallest of 1000 back-to-back pairs).
    pub clock_overhead: u64,
    /// Ticks whose status was not `ok` (the synthetic state is always fine: a non-zero count
    /// is a bug).
    pub rejected: u64,
    /// What the thread was granted.
    pub granted: Granted,
}

fn now_ns() -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec; CLOCK_MONOTONIC always exists on Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

fn sleep_until(deadline_ns: u64) {
    let ts = libc::timespec {
        tv_sec: (deadline_ns / 1_000_000_000) as libc::time_t,
        tv_nsec: (deadline_ns % 1_000_000_000) as libc::c_long,
    };
    // SAFETY: a valid timespec; a NULL remainder is allowed with TIMER_ABSTIME. EINTR is
    // retried: the deadline is absolute, so a retry sleeps only what is left.
    while unsafe {
        libc::clock_nanosleep(
            libc::CLOCK_MONOTONIC,
            libc::TIMER_ABSTIME,
            &ts,
            std::ptr::null_mut(),
        )
    } == libc::EINTR
    {}
}

fn os_error(what: &str, code: i32) -> String {
    format!("{what}: {}", std::io::Error::from_raw_os_error(code))
}

/// Asks for what `opts` names, for the calling thread.
fn request(opts: &Options) -> Granted {
    let locked = opts.lock_memory.then(|| {
        // SAFETY: plain system call with constant flags.
        if unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) } == 0 {
            Ok(())
        } else {
            Err(os_error(
                "mlockall",
                std::io::Error::last_os_error().raw_os_error().unwrap_or(0),
            ))
        }
    });
    let cpu = opts.cpu.map(|cpu| {
        if cpu >= libc::CPU_SETSIZE as usize {
            return Err(format!("CPU {cpu} is beyond the CPU set"));
        }
        // SAFETY: a zeroed cpu_set_t is the empty set; CPU_SET stays in bounds (checked above).
        unsafe {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            libc::CPU_SET(cpu, &mut set);
            if libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) == 0 {
                Ok(cpu)
            } else {
                Err(os_error(
                    "sched_setaffinity",
                    std::io::Error::last_os_error().raw_os_error().unwrap_or(0),
                ))
            }
        }
    });
    let fifo = opts.priority.map(|priority| {
        let param = libc::sched_param {
            sched_priority: priority,
        };
        // SAFETY: the calling thread's handle and a valid sched_param.
        let code =
            unsafe { libc::pthread_setschedparam(libc::pthread_self(), libc::SCHED_FIFO, &param) };
        if code == 0 {
            Ok(priority)
        } else {
            Err(os_error("pthread_setschedparam(SCHED_FIFO)", code))
        }
    });
    Granted { fifo, locked, cpu }
}

/// The measured state and reference at tick `n`, for `dof` joints, into the buffers.
struct Motion {
    q: Vec<f64>,
    qd: Vec<f64>,
    q_d: Vec<f64>,
    qd_d: Vec<f64>,
    qdd_d: Vec<f64>,
}

impl Motion {
    fn new(dof: usize) -> Self {
        let z = vec![0.0; dof];
        Self {
            q: z.clone(),
            qd: z.clone(),
            q_d: z.clone(),
            qd_d: z.clone(),
            qdd_d: z,
        }
    }

    /// A 0.5 rad, 1 rad/s sine per joint (phases apart), tracked with a 0.01 rad error.
    fn at(&mut self, t: f64) {
        for j in 0..self.q.len() {
            let (s, c) = (t + j as f64).sin_cos();
            self.q_d[j] = 0.5 * s;
            self.qd_d[j] = 0.5 * c;
            self.qdd_d[j] = -0.5 * s;
            self.q[j] = self.q_d[j] - 0.01 * c;
            self.qd[j] = self.qd_d[j] + 0.01 * s;
        }
    }
}

/// Runs `controller` on a new thread as [`Options`] say; `done` counts the ticks run so far
/// (warm-up included), for a progress bar. Returns the record once every tick has run.
pub fn run(
    mut controller: DynController,
    opts: &Options,
    done: &AtomicU64,
) -> Result<Record, String> {
    opts.check()?;
    let opts = opts.clone();
    std::thread::scope(|scope| {
        std::thread::Builder::new()
            .name("usde-rt-bench".into())
            .spawn_scoped(scope, move || measure(&mut controller, &opts, done))
            .map_err(|e| format!("cannot start the benchmark thread: {e}"))?
            .join()
            .map_err(|_| "the benchmark thread panicked".to_string())
    })
}

fn measure(controller: &mut DynController, opts: &Options, done: &AtomicU64) -> Record {
    let granted = request(opts);
    let dof = controller.dof();
    let period = opts.period_ns();
    let dt = period as f64 * 1e-9;
    let spin = (opts.spin * 1e9).round() as u64;
    let total = opts.warmup + opts.ticks;
    // Everything the loop writes is allocated (and touched) here, before the first tick.
    let mut record = Record {
        step: vec![0; opts.ticks],
        latency: vec![0; opts.ticks],
        period: vec![0; opts.ticks],
        allocations: vec![0; opts.ticks],
        missed: 0,
        clock_overhead: u64::MAX,
        rejected: 0,
        granted,
    };
    let mut motion = Motion::new(dof);
    let mut tau = vec![0.0; dof];
    for _ in 0..1000 {
        let a = now_ns();
        let b = now_ns();
        record.clock_overhead = record.clock_overhead.min(b - a);
    }
    let mut deadline = now_ns() + period;
    let mut last_wake = deadline - period;
    for n in 0..total {
        let woke = if spin == 0 {
            sleep_until(deadline);
            now_ns()
        } else {
            sleep_until(deadline.saturating_sub(spin));
            loop {
                let t = now_ns();
                if t >= deadline {
                    break t;
                }
                std::hint::spin_loop();
            }
        };
        motion.at(n as f64 * dt);
        // The step is given the measured interval since the last wake-up, as a drive gives it.
        let measured = (woke - last_wake) as f64 * 1e-9;
        let allocated = allocations();
        let start = now_ns();
        let status = controller.step(
            &motion.q,
            &motion.qd,
            measured,
            None,
            &motion.q_d,
            &motion.qd_d,
            &motion.qdd_d,
            &mut tau,
        );
        let end = now_ns();
        let allocated = allocations() - allocated;
        if !matches!(status, Ok(s) if s.is_ok()) {
            record.rejected += 1;
        }
        if let Some(i) = n.checked_sub(opts.warmup) {
            record.step[i] = end - start;
            record.latency[i] = woke.saturating_sub(deadline);
            record.period[i] = woke - last_wake;
            record.allocations[i] = allocated.min(u32::MAX as u64) as u32;
        }
        last_wake = woke;
        deadline += period;
        let after = now_ns();
        if after > deadline {
            let behind = (after - deadline).div_ceil(period);
            deadline += behind * period;
            if n >= opts.warmup {
                record.missed += behind;
            }
        }
        done.store(n as u64 + 1, Ordering::Relaxed);
    }
    record
}

/// Percentiles of one distribution \[ns\] (nearest rank).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Distribution {
    pub min: u64,
    pub mean: f64,
    pub p50: u64,
    pub p99: u64,
    pub p999: u64,
    pub p9999: u64,
    pub max: u64,
}

impl Distribution {
    /// Of `values` (not empty).
    pub fn of(values: &[u64]) -> Self {
        let mut v = values.to_vec();
        v.sort_unstable();
        // Nearest rank: the smallest value with at least a fraction p of the values at or below.
        let rank = |p: f64| v[((p * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1];
        Self {
            min: v[0],
            mean: v.iter().map(|&x| x as f64).sum::<f64>() / v.len() as f64,
            p50: rank(0.5),
            p99: rank(0.99),
            p999: rank(0.999),
            p9999: rank(0.9999),
            max: v[v.len() - 1],
        }
    }
}

/// The figures of a [`Record`].
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    pub step: Distribution,
    pub latency: Distribution,
    pub period: Distribution,
    /// Ticks whose torque was out later than the budget after their deadline.
    pub overruns: u64,
    /// The longest run of consecutive overrunning ticks (Franka stops the arm at 20).
    pub longest_overrun_streak: u64,
    /// Allocations over all recorded ticks, and the most in one tick.
    pub allocations: u64,
    pub max_allocations_per_tick: u32,
}

impl Summary {
    /// Of `record`, with overruns against `budget_ns`.
    pub fn of(record: &Record, budget_ns: u64) -> Self {
        let (mut overruns, mut streak, mut longest) = (0, 0, 0);
        for (l, s) in record.latency.iter().zip(&record.step) {
            if l + s > budget_ns {
                overruns += 1;
                streak += 1;
                longest = longest.max(streak);
            } else {
                streak = 0;
            }
        }
        Self {
            step: Distribution::of(&record.step),
            latency: Distribution::of(&record.latency),
            period: Distribution::of(&record.period),
            overruns,
            longest_overrun_streak: longest,
            allocations: record.allocations.iter().map(|&a| a as u64).sum(),
            max_allocations_per_tick: record.allocations.iter().copied().max().unwrap_or(0),
        }
    }
}

/// `(bin centre, count)` of `values` \[ns\] in bins evenly spaced in log scale, `per_decade`
/// of them per factor of ten, from the smallest to the largest value (empty bins included, so
/// that a gap shows).
pub fn log_histogram(values: &[u64], per_decade: usize) -> Vec<(f64, u64)> {
    let lo = values.iter().copied().min().unwrap_or(1).max(1) as f64;
    let hi = values.iter().copied().max().unwrap_or(1).max(1) as f64;
    let step = 1.0 / per_decade as f64;
    let first = (lo.log10() / step).floor() as i64;
    let last = (hi.log10() / step).floor() as i64;
    let mut counts = vec![0u64; (last - first + 1) as usize];
    for &v in values {
        let b = ((v.max(1) as f64).log10() / step).floor() as i64;
        counts[(b.clamp(first, last) - first) as usize] += 1;
    }
    counts
        .into_iter()
        .enumerate()
        .map(|(i, c)| (10f64.powf((first as f64 + i as f64 + 0.5) * step), c))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[global_allocator]
    static COUNTING: Counting = Counting;

    #[test]
    fn the_counter_counts_this_threads_allocations_only() {
        let before = allocations();
        let v: Vec<u8> = Vec::with_capacity(64);
        assert_eq!(allocations() - before, 1);
        drop(v);
        let before = allocations();
        let theirs = std::thread::spawn(|| {
            let start = allocations();
            let v: Vec<Vec<u8>> = (0..100).map(|i| vec![0; i + 1]).collect();
            drop(v);
            allocations() - start
        })
        .join()
        .unwrap();
        // The other thread counted its 101 allocations; this one only what spawning costs it
        // (the join handle, the thread's name: a few), not the other's.
        assert_eq!(theirs, 101);
        let mine = allocations() - before;
        let before = allocations();
        let _: Vec<u8> = vec![0; 10];
        assert_eq!(allocations() - before, 1);
        assert!(mine < 10, "{mine}");
    }

    #[test]
    fn a_dyn_controller_step_allocates_nothing() {
        use usde_core::compose::Kind;
        use usde_core::dynamic::{Config, DynArm};
        for kind in Kind::ALL {
            let mut c = DynController::new(&DynArm::scara(), &Config::new(kind, 2, 1e-3)).unwrap();
            let mut m = Motion::new(2);
            let mut tau = vec![0.0; 2];
            m.at(0.1);
            let before = allocations();
            for _ in 0..100 {
                c.step(&m.q, &m.qd, 1e-3, None, &m.q_d, &m.qd_d, &m.qdd_d, &mut tau)
                    .unwrap();
            }
            assert_eq!(allocations() - before, 0, "{kind:?}");
        }
    }

    #[test]
    fn percentiles_are_nearest_rank() {
        let v: Vec<u64> = (1..=10_000).rev().collect();
        let d = Distribution::of(&v);
        assert_eq!(
            (d.min, d.p50, d.p99, d.p999, d.p9999, d.max),
            (1, 5000, 9900, 9990, 9999, 10_000)
        );
        assert_eq!(d.mean, 5000.5);
        let one = Distribution::of(&[7]);
        assert_eq!((one.p50, one.p9999, one.max), (7, 7, 7));
    }

    #[test]
    fn overruns_and_their_longest_streak() {
        let record = Record {
            step: vec![10, 10, 10, 10, 10, 10],
            latency: vec![0, 100, 100, 0, 100, 0],
            period: vec![1; 6],
            allocations: vec![0, 0, 2, 0, 0, 1],
            missed: 0,
            clock_overhead: 0,
            rejected: 0,
            granted: Granted {
                fifo: None,
                locked: None,
                cpu: None,
            },
        };
        let s = Summary::of(&record, 50);
        assert_eq!((s.overruns, s.longest_overrun_streak), (3, 2));
        assert_eq!((s.allocations, s.max_allocations_per_tick), (3, 2));
    }

    #[test]
    fn histogram_counts_every_value_once() {
        let v = [1u64, 9, 10, 11, 99, 100, 5000];
        let h = log_histogram(&v, 10);
        assert_eq!(h.iter().map(|b| b.1).sum::<u64>(), v.len() as u64);
        // 10 and 11 share the bin [10, 12.6); 9 is in the one below.
        let bin = |x: f64| {
            h.iter()
                .find(|b| b.0 / x < 1.13 && x / b.0 < 1.13)
                .unwrap()
                .1
        };
        assert_eq!(bin(11.2), 2);
        assert!(h.windows(2).all(|w| w[0].0 < w[1].0));
    }

    #[test]
    fn a_short_run_records_every_tick() {
        use usde_core::compose::Kind;
        use usde_core::dynamic::{Config, DynArm};
        let c = DynController::new(&DynArm::scara(), &Config::new(Kind::Usde, 2, 1e-4)).unwrap();
        let opts = Options {
            rate: 10_000.0,
            ticks: 500,
            warmup: 50,
            budget: 1e-4,
            priority: None,
            lock_memory: false,
            cpu: None,
            spin: 0.0,
        };
        let done = AtomicU64::new(0);
        let r = run(c, &opts, &done).unwrap();
        assert_eq!(done.load(Ordering::Relaxed), 550);
        assert_eq!(r.step.len(), 500);
        assert_eq!(r.rejected, 0);
        assert!(r.step.iter().all(|&s| s > 0));
        assert_eq!(r.allocations.iter().sum::<u32>(), 0);
        // The periods average the rate's (the loop keeps absolute deadlines; a skipped one
        // makes its tick's period longer). Loose: a loaded machine may wake the last tick late.
        let mean = r.period.iter().sum::<u64>() as f64 / (500 + r.missed) as f64;
        assert!((50_000.0..200_000.0).contains(&mean), "{mean}");
        let bad = Options {
            rate: f64::NAN,
            ..opts.clone()
        };
        assert!(bad.check().unwrap_err().contains("--rate"));
        assert!(Options {
            ticks: 0,
            ..opts.clone()
        }
        .check()
        .unwrap_err()
        .contains("--ticks"));
        assert!(Options {
            priority: Some(0),
            ..opts.clone()
        }
        .check()
        .unwrap_err()
        .contains("--priority"));
        // Counts from the command line are bounded before they size the records.
        let refused = |o: Options| o.check().unwrap_err();
        for (ticks, warmup, words) in [
            (usize::MAX, 0, "--ticks: at most 10000000 ticks"),
            (MAX_TICKS + 1, 0, "--ticks: at most"),
            (1000, 1_000_000_000_000, "--warmup: at most"),
            (usize::MAX, usize::MAX, "--ticks: at most"),
        ] {
            let e = refused(Options {
                ticks,
                warmup,
                ..opts.clone()
            });
            assert!(e.contains(words), "{ticks} {warmup}: {e}");
        }
        let slow = refused(Options {
            rate: 10.0,
            ticks: 1_000_000,
            ..opts.clone()
        });
        assert!(slow.contains("would run 27.8 h; at most 24 h"), "{slow}");
        assert!(Options {
            spin: 1e-4,
            ..opts.clone()
        }
        .check()
        .unwrap_err()
        .contains("--spin"));
        // Spinning to the deadline: no tick wakes before it.
        let c = DynController::new(&DynArm::scara(), &Config::new(Kind::Mude, 2, 1e-4)).unwrap();
        let r = run(c, &Options { spin: 2e-5, ..opts }, &done).unwrap();
        assert_eq!(r.step.len(), 500);
        assert_eq!(r.allocations.iter().sum::<u32>(), 0);
    }
}
