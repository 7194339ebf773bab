//! Batched rollouts of many robots, open and closed loop (notes §9 "integration";
//! the benchmark workloads are on the [benchmarks](crate::benchmarks) page).
//!
//! A rollout advances `N` robots ("the batch") by `T` fixed steps of `dt` seconds with
//! a [`FixedStep`] method, the input held over each step (zero-order hold). Everything
//! crosses the API as flat row-major `f64` slices, so a NumPy array maps onto it
//! without copying:
//!
//! ```text
//! initial states  (N | 1, NX)          InitialStates::new(values, rows)
//! controls        (N | 1, T | 1, NU)   Controls::new(values, rows, steps)
//! models          [M; N | 1]           one model per robot, or one shared by all
//! output A        (N, T + 1, NX)       Output::Trajectory, row 0 = initial state
//! output B        (N, NX)              Output::Final, the state after T steps
//!
//! element (n, k, j) of A is output[(n * (T + 1) + k) * NX + j]
//! element (n, k, j) of the controls is values[(n' * T' + k') * NU + j]
//!         with n' = n if rows = N else 0, k' = k if steps = T else 0
//! ```
//!
//! A leading dimension of 1 broadcasts (as in MuJoCo's `rollout`): one initial state
//! for every robot, one control sequence for every robot, one control held for every
//! step. Closed-loop rollouts ([`rollout_closed_loop`]) take a [`Controller`] instead
//! of controls; it reads the state at the start of each step `k`, at time
//! `t = k·dt`.
//!
//! # Policy
//! - `N ≥ 1` robots (an empty batch is an [`Error::Invalid`] on `robots`); `T ≥ 0`
//!   steps (with `T = 0` the trajectory is the initial states alone).
//! - Everything but the controls' values is validated before any work starts: shapes
//!   give [`Error::Shape`] naming the buffer with the expected and the given shape,
//!   `dt` goes through [`check::time_step`] and, for every model, through
//!   [`check_stable_step`] (a step past the method's stability bound for the model's
//!   [`fastest_rate`](Dynamics::fastest_rate) is an [`Error::StepTooLarge`]); a
//!   closed loop also checks the controller's
//!   [`closed_loop_rate`](Controller::closed_loop_rate)
//!   ([`check_stable_closed_loop`]); an output too large to address gives
//!   [`Error::TooLarge`]. No input can make a rollout panic.
//! - Work is split over robots with rayon in chunks of [`ROBOTS_PER_TASK`] robots
//!   (more for short rollouts, fewer for a small batch so that every thread has
//!   work: [`task_robots`]). Called from outside any pool, a rollout on rayon's
//!   global pool does not wait for the pool's workers to wake: the calling thread
//!   claims chunks from the start and the workers join it, then stay awake 0.5 ms
//!   for the next rollout ([`on_this_thread`] keeps a rollout on the calling thread
//!   alone).
//!   Each robot's arithmetic depends only on its own inputs, never on the chunking
//!   or the thread count, so results are bit-identical whatever the pool. A chunk
//!   steps its robots in blocks of 8 lanes; a chunk of one robot (a batch of one,
//!   or a batch's last robot alone in its chunk) in a block of one lane, whose
//!   operations on that robot are the same, so its bits are too.
//! - Nothing is allocated inside the time loop; peak memory is the output plus a
//!   small constant per thread. The output is written by the threads that compute
//!   it, so fresh memory (e.g. from [`Batch::zeroed_output`], on huge pages where
//!   the OS offers them, or `numpy.zeros`) is first touched in parallel.
//! - A divergence check, on by default ([`Batch::with_finite_check`]), returns
//!   [`Error::NonFiniteState`] for the lowest-numbered robot whose state became NaN,
//!   infinite or larger in magnitude than [`Batch::with_state_limit`] (default
//!   [`DEFAULT_STATE_LIMIT`] = 1e10, MuJoCo's threshold), at the first such step and
//!   component, with the likely cause. It looks at the states every 32 steps and
//!   replays that tile to find the step, so it costs under 1 %.
//! - Optional: a cancellation flag ([`Batch::with_cancel`]) checked every
//!   [`CANCEL_CHECK_STEPS`] steps returns [`Error::Interrupted`].
//! - Errors found before the first step (shapes, `dt`, stability, memory) leave the
//!   output untouched; after an error found during the run ([`Error::Interrupted`],
//!   [`Error::NonFiniteState`], an inadmissible control) the output's contents are
//!   unspecified.
//!
//! # One engine for every model
//! The engine knows no model: it runs any [`Dynamics`] with any [`FixedStep`]
//! method ([`Euler`](crate::Euler), [`Rk4`](crate::Rk4), [`Exact`](crate::Exact)), open loop or
//! under any [`Controller`], on blocks of robots in lock-step, each robot one lane of
//! an 8-lane number type (see [`crate::lanes`]: one AVX-512 register per value on that
//! instruction set, a [`Lanes<8>`](crate::lanes::Lanes) elsewhere). A model written against
//! [`Real`] — the library's or a user's — gets the SIMD path
//! without any code of its own here; per-robot parameters are gathered into lanes once
//! per block.
//!
//! - The block loop is compiled for AVX-512, AVX2 and the build's baseline (SSE2 on
//!   x86-64) and chosen at run time for the CPU (no `-C target-cpu` needed);
//!   [`simd_level`] names the one in use, and the environment variable
//!   `DIFFDRIVE_SIMD=avx2` or `=portable` lowers it (read once per process; an
//!   unknown value is reported on standard error and ignored).
//! - A trajectory ([`Output::Trajectory`]) of at least 1 MiB is written on the
//!   AVX-512 level by streaming (non-temporal) stores of whole cache lines, which
//!   do not read each line before overwriting it and leave the caches to the
//!   inputs; `DIFFDRIVE_STREAM=always` or `=never` overrides the size rule (read
//!   once per process). The bits written are the same.
//! - On the AVX-512 level an open loop of a model with one state steps four blocks
//!   of robots side by side, of two states two, and prefetches their controls ahead
//!   of the tile that reads them: such a step is a short chain of dependent
//!   operations, and one block at a time waited on that chain and on memory (the
//!   one-state motor's RK4 rollout ran 2.2× faster to its final states, 2.0× with
//!   its trajectory; its exact step 1.3× and 1.05×). Any model with one or two
//!   states gets this, a user's too; the bits are those of one block at a time.
//! - Accuracy: the lane path agrees with the scalar path ([`rollout_scalar`],
//!   [`rollout_closed_loop_scalar`]: one robot at a time in `f64`, the textbook
//!   evaluation) to 1e-12 on every model, tested. They round differently only where
//!   lanes compute `sin`/`cos` by polynomials (≤ 2 ulp) and carry a heading's
//!   `sin, cos` by small rotations across RK4 stages and steps (recomputed from the
//!   stored heading every 32 steps to bound drift).
//! - The lanes use no fused multiply-add, so every instruction set, and every thread
//!   count and chunking, gives the same bits.
//! - Memory: each thread keeps one tile of 32 steps of controls and states (of each
//!   block it steps side by side) on its stack (under 24 KiB); the measured peak of
//!   a W1 trajectory rollout (4096 × 1001 × 3, through Python) is the 96 096 KiB
//!   output plus a few KiB.
//!
//! # Inputs read while the rollout runs
//! The engine reads each tile of controls when it reaches it and checks every row
//! it reads with the model's [`check_input`](Dynamics::check_input): a control that
//! is inadmissible when it is read is always refused, with
//! [`Error::Invalid`] naming `controls[robot, step]`, whenever it was written.
//! Buffers shared with other threads (NumPy arrays another Python thread may write
//! while the GIL is released) are read through relaxed atomic loads
//! ([`Controls::shared`], [`InitialStates::shared`]) or, for the controls on the
//! AVX2 and AVX-512 levels, vector loads in inline assembly (which the compiler
//! cannot see into; each aligned 8-byte element is read whole), never as a Rust
//! slice, so a concurrent writer is not undefined behaviour; which value of a
//! concurrently written element a rollout sees is unspecified.
//!
//! # Example
//! ```
//! use diffdrive_core::kinematics::Unicycle;
//! use diffdrive_core::rollout::{rollout, Batch, Controls, InitialStates, Output};
//! use diffdrive_core::Rk4;
//!
//! // 2 robots, 100 steps of 10 ms, both starting at the origin, driving straight at
//! // 1 m/s (one control broadcast over robots and steps).
//! let batch = Batch::new(2, 100, 0.01, Output::Final)?;
//! let mut out = batch.zeroed_output(3)?;
//! rollout(
//!     Rk4,
//!     &[Unicycle],
//!     InitialStates::new(&[0.0, 0.0, 0.0], 1),
//!     Controls::new(&[1.0, 0.0], 1, 1),
//!     &batch,
//!     &mut out,
//! )?;
//! assert!((out[0] - 1.0).abs() < 1e-12 && (out[3] - 1.0).abs() < 1e-12);
//! # Ok::<(), diffdrive_core::Error>(())
//! ```
//!
//! Closed loop: the hand points of 8 robots track phase-shifted points of a unit
//! circle (notes §8), the tracker running inside the rollout.
//!
//! ```
//! use diffdrive_core::hand_point::{CircleReference, HandPoint, HandTracker};
//! use diffdrive_core::kinematics::Unicycle;
//! use diffdrive_core::rollout::{rollout_closed_loop, Batch, InitialStates, Output};
//! use diffdrive_core::Rk4;
//! use nalgebra::Vector2;
//!
//! let reference = CircleReference::new(Vector2::zeros(), 1.0, 0.5, 8)?;
//! let tracker = HandTracker::new(HandPoint::new(0.1)?, Vector2::new(2.0, 2.0), reference)?;
//! let batch = Batch::new(8, 1000, 0.01, Output::Trajectory)?;
//! let mut out = batch.zeroed_output(3)?; // (8, 1001, 3)
//! rollout_closed_loop(Rk4, &[Unicycle], &tracker, InitialStates::new(&[0.0; 3], 1), &batch, &mut out)?;
//! assert_eq!(batch.output_shape(3), [8, 1001, 3]);
//! # Ok::<(), diffdrive_core::Error>(())
//! ```

use std::marker::PhantomData;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use rayon::prelude::*;

use crate::error::{Error, Result, check};
use crate::integrate::{Dynamics, FixedStep, check_stable_closed_loop, check_stable_step};
use crate::lanes::{Lanes, Real};

mod buffer;
mod dispatch;
mod engine;
mod team;
mod transpose;

pub use crate::integrate::Controller;
pub use buffer::OutputBuffer;

use engine::{Inputs, Job, NoController};

/// The default [`Batch::with_state_limit`]: a state component beyond `1e10` in
/// magnitude (in its SI unit) is taken as divergence, as MuJoCo does.
pub const DEFAULT_STATE_LIMIT: f64 = 1e10;

/// Robots per rayon task of a large batch of long rollouts; short rollouts get
/// larger tasks, and a batch too small to give every thread such a task smaller
/// ones ([`task_robots`]). Either way a multiple of 8, the lane count of the
/// rollouts' blocks on every instruction set (no block but a task's last is
/// partial); a robot's arithmetic depends only on its own inputs, never on the task
/// it is in, so the results do not depend on the pool.
pub const ROBOTS_PER_TASK: usize = 32;

/// Robots per rayon task for a batch of `robots` advanced `steps` steps on
/// `threads` threads, a multiple of 8:
///
/// - [`ROBOTS_PER_TASK`] for a large batch;
/// - for a short rollout, enough robots that a task holds about
///   [`TASK_ROBOT_STEPS`] robot-steps (a multiple of 32): each task gathers its
///   models and method constants and sets up its blocks once, which at 32 robots of
///   40 steps of a one-state exact step was much of its time (Rust, 2 threads,
///   10⁵ robots, M robot-steps/s: final states 1077–1277 → 1447–1677, trajectory
///   571–734 → 729–863);
/// - at most `⌈robots / threads⌉` rounded up (at least 8), so that a small batch
///   still gives every thread work: with fixed 32-robot tasks, 20 robots were one
///   task on one core, and a one-state exact step's trajectory over 10⁵ steps ran at
///   0.6× two-thread Numba. Not finer: a one- or two-state model steps a task's
///   blocks side by side, which one-block tasks would give up (whether they cost
///   20 robots' final states could not be told: identical builds measured
///   1280–1500 or 2170–2300 M robot-steps/s from run to run);
/// - then evened out over a number of tasks that is a multiple of `threads`:
///   4096 robots × 20 steps had been tasks of 1664, 1664 and 768 robots, two of
///   them on one thread. Rust, 2 threads, medians of 40 calls in 8 alternated
///   rounds, M robot-steps/s: 4096 × 20, final states, the two-state exact step
///   2124 → 2565 and the coupled drive 182 → 208; 4096 × 40, the one-state exact
///   step's trajectory 1699 → 1864.
///
/// ```
/// use diffdrive_core::rollout::task_robots;
/// assert_eq!(task_robots(4096, 1000, 2), 32);
/// assert_eq!(task_robots(4096, 20, 2), 1024);
/// assert_eq!(task_robots(100_000, 40, 2), 824);
/// assert_eq!(task_robots(40, 1000, 2), 24);
/// assert_eq!(task_robots(20, 1000, 2), 16);
/// assert_eq!(task_robots(1, 0, 0), 8);
/// assert_eq!(task_robots(0, 10, 2), 8);
/// ```
pub fn task_robots(robots: usize, steps: usize, threads: usize) -> usize {
    let threads = threads.max(1);
    let fill = (TASK_ROBOT_STEPS / steps.max(1)).next_multiple_of(ROBOTS_PER_TASK);
    let size = robots
        .div_ceil(threads)
        .next_multiple_of(8)
        .clamp(8, fill.max(ROBOTS_PER_TASK));
    // As many tasks as a multiple of the threads (at least one), the same size.
    let tasks = robots.div_ceil(size).next_multiple_of(threads).max(1);
    robots.div_ceil(tasks).next_multiple_of(8).max(8)
}

/// Robot-steps a task of a short rollout is given at least ([`task_robots`]).
pub const TASK_ROBOT_STEPS: usize = 32 * 1024;

/// The default [`Batch::with_serial_below`]: a rollout whose work would take less
/// than 50 µs on one thread runs on the calling thread.
///
/// Handing work to the thread pool and waiting for it costs a wake-up of its
/// workers and of the caller: 10–25 µs on a 2-core VM when calls follow each other,
/// 25–60 µs when the workers had gone to sleep between calls (as between the
/// control periods of a planner), and more in its slow minutes. A rollout of
/// one-state exact steps, Rust, 2 threads, median µs per call with 300 µs between
/// calls, on the pool / on the calling thread: 64 robots × 10 steps 32 / 2.2,
/// 1024 × 10 51–55 / 24, 1024 × 50 75–78 / 52–67, 4096 × 20 138–252 / 118;
/// 10⁴ × 50 stays on the pool (384–480 there, 525–538 on one thread).
pub const DEFAULT_SERIAL_BELOW: Duration = Duration::from_micros(50);

thread_local! {
    /// Whether rollouts started on this thread stay on it ([`on_this_thread`]).
    static ON_THIS_THREAD: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Run `work` with every rollout it starts on this thread advanced on this thread
/// alone: no chunk goes to rayon's pool and no worker is woken, as if the pool
/// had one thread. For callers that parallelise above the library (one rollout per
/// process or per task of their own scheduler) and for short rollouts whose
/// hand-over would cost more than they take.
///
/// `rayon::ThreadPool::install` on a pool of one thread does the same work on that
/// thread while the caller waits: the hand-over and the two wake-ups cost 15–60 µs
/// per call on a 2-core VM, more than a short rollout takes. Through Python
/// (`threads=1`, which calls this), a one-state exact step's trajectory, medians of
/// 300 calls: 64 robots × 20 steps 69 µs on a pool of one thread, 7 µs here;
/// 512 × 20 78 µs against 20–22 µs.
///
/// Results are the same bits as on any pool (they never depend on the thread
/// count). Nested calls are fine; the setting ends with `work`, also when it
/// panics.
///
/// ```
/// use diffdrive_core::Exact;
/// use diffdrive_core::motor::{DcMotor, DcMotorParams};
/// use diffdrive_core::rollout::{Batch, Controls, InitialStates, Output, on_this_thread, rollout};
/// let motor = DcMotor::new(DcMotorParams::illustrative_soccer())?;
/// let batch = Batch::new(64, 20, 0.001, Output::Final)?;
/// let mut out = batch.zeroed_output(1)?;
/// on_this_thread(|| {
///     rollout(Exact, &[motor], InitialStates::new(&[0.0], 1), Controls::new(&[6.0], 1, 1), &batch, &mut out)
/// })?;
/// assert!(out[0] > 0.0);
/// # Ok::<(), diffdrive_core::Error>(())
/// ```
pub fn on_this_thread<T>(work: impl FnOnce() -> T) -> T {
    /// Puts the caller's setting back, on return and on unwinding.
    struct Restore(bool);
    impl Drop for Restore {
        fn drop(&mut self) {
            ON_THIS_THREAD.with(|f| f.set(self.0));
        }
    }
    let _restore = Restore(ON_THIS_THREAD.with(|f| f.replace(true)));
    work()
}

/// The threads a rollout started here may use: 1 inside [`on_this_thread`], else
/// the current rayon pool's.
pub(crate) fn available_threads() -> usize {
    if ON_THIS_THREAD.with(std::cell::Cell::get) {
        1
    } else {
        rayon::current_num_threads()
    }
}

/// Robot-steps from which a rollout goes to the pool without being timed first
/// ([`Batch::with_serial_below`]). Timing the first robots delays the hand-over
/// by their time, long enough for the pool's workers to fall asleep: 4096 robots
/// × 20 steps (82 Ki robot-steps), criterion, back-to-back calls, timed first
/// then pooled / pooled at once, µs: one-state exact step 98 / 82, RK4 unicycle
/// 469 / 434. The cheapest step seen (one state, exact) is about 1.2·10⁹
/// robot-steps/s on one thread at such short horizons, so a batch this size
/// takes it over 50 µs. (With 300 µs between calls the calling thread won at
/// 4096 × 20, see [`DEFAULT_SERIAL_BELOW`]: the line trades the two cases.)
pub const PROBE_UP_TO_ROBOT_STEPS: usize = 1 << 16;

/// At most about this many robot-steps are advanced on the calling thread to time
/// a rollout ([`Batch::with_serial_below`]).
pub const PROBE_ROBOT_STEPS: usize = 8192;

/// Steps between two reads of the cancellation flag ([`Batch::with_cancel`]).
pub const CANCEL_CHECK_STEPS: usize = 256;

/// What a rollout writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Output {
    /// Mode A: the full trajectory, shape `(N, T + 1, NX)`, row `k` the state at
    /// `t = k·dt` (s), row 0 the initial state.
    #[default]
    Trajectory,
    /// Mode B: the final states only, shape `(N, NX)`, the state at `t = T·dt`.
    Final,
}

/// Size and options of one batched rollout: `robots` `N`, `steps` `T`, step `dt` (s),
/// the [`Output`] mode, and the optional cancellation flag and finite check.
///
/// The model-dependent sizes `NX`, `NU` come from the model's type at the call.
#[derive(Debug, Clone, Copy)]
pub struct Batch<'a> {
    robots: usize,
    steps: usize,
    dt: f64,
    output: Output,
    finite_check: bool,
    state_limit: f64,
    cancel: Option<&'a AtomicBool>,
    control_period: usize,
    serial_below: Duration,
}

impl<'a> Batch<'a> {
    /// A batch of `robots` `N ≥ 1` robots advanced by `steps` `T ≥ 0` steps of `dt`
    /// seconds (finite, > 0), writing `output`. No cancellation; the divergence
    /// check on, at [`DEFAULT_STATE_LIMIT`].
    ///
    /// # Errors
    /// [`Error::Invalid`] naming `robots` for `N = 0`; [`Error::NotFinite`] or
    /// [`Error::NotPositive`] naming `dt`.
    pub fn new(robots: usize, steps: usize, dt: f64, output: Output) -> Result<Self> {
        if robots == 0 {
            return Err(Error::Invalid {
                name: "robots",
                value: 0.0,
                rule: "a batch needs at least one robot".into(),
            });
        }
        Ok(Self {
            robots,
            steps,
            dt: check::time_step(dt)?,
            output,
            finite_check: true,
            state_limit: DEFAULT_STATE_LIMIT,
            cancel: None,
            control_period: 1,
            serial_below: DEFAULT_SERIAL_BELOW,
        })
    }

    /// Run on the calling thread a rollout whose work would take less than `time`
    /// on one thread; default [`DEFAULT_SERIAL_BELOW`]. `Duration::ZERO` always
    /// hands the robots to rayon's pool, except a batch of one block of lanes (at
    /// most 8 robots) or a pool of one thread, which could not run on more than one
    /// thread anyway and always run on the calling thread.
    ///
    /// The time is estimated, whatever the model, method and controller, by
    /// advancing the first robots (a sixteenth of the batch, a multiple of 8, about
    /// [`PROBE_ROBOT_STEPS`] robot-steps at most) on the calling thread and timing
    /// them; the rest then stays on this thread or goes to the pool. Batches of
    /// [`PROBE_UP_TO_ROBOT_STEPS`] robot-steps or more go to the pool untimed.
    /// Results are the same bits either way: a robot's arithmetic never depends on
    /// where it runs. Small rollouts called often (a planner's samples every
    /// control period) are bounded by the pool's wake-ups, not their arithmetic;
    /// see [`DEFAULT_SERIAL_BELOW`] for the measurements.
    pub fn with_serial_below(mut self, time: Duration) -> Self {
        self.serial_below = time;
        self
    }

    /// The work below which a rollout runs on the calling thread
    /// ([`with_serial_below`](Self::with_serial_below)).
    pub fn serial_below(&self) -> Duration {
        self.serial_below
    }

    /// Whether to check that every state stays finite and within the
    /// [state limit](Self::with_state_limit), stopping with
    /// [`Error::NonFiniteState`] at the first violation (lowest robot index, then
    /// first step, then first component). On by default; it looks at the states once
    /// every 32 steps (and replays those 32 steps to find the step), costing under
    /// 1 %. Off, a diverging robot's output fills with NaN or infinities silently.
    pub fn with_finite_check(mut self, enabled: bool) -> Self {
        self.finite_check = enabled;
        self
    }

    /// The magnitude (in each state component's SI unit, > 0, may be `+∞`) beyond
    /// which the divergence check reports a state, as for NaN and infinity; default
    /// [`DEFAULT_STATE_LIMIT`].
    ///
    /// # Errors
    /// [`Error::NotPositive`] (or [`Error::NotFinite`] for NaN) naming `state_limit`.
    pub fn with_state_limit(mut self, limit: f64) -> Result<Self> {
        if limit.is_nan() {
            return Err(Error::NotFinite {
                name: "state_limit",
                value: limit,
            });
        }
        if limit <= 0.0 {
            return Err(Error::NotPositive {
                name: "state_limit",
                value: limit,
            });
        }
        self.state_limit = limit;
        Ok(self)
    }

    /// Stop with [`Error::Interrupted`] soon after `flag` becomes `true` (it is read
    /// every [`CANCEL_CHECK_STEPS`] steps of each robot block, e.g. set by a Ctrl-C
    /// handler on another thread).
    pub fn with_cancel(mut self, flag: &'a AtomicBool) -> Self {
        self.cancel = Some(flag);
        self
    }

    /// Closed loops only: evaluate the controller (or [`Policy`](crate::policy::Policy))
    /// at the start of every `period`-th step (`k = 0, period, 2·period, …`) and hold
    /// its input over the steps between, as a digital controller slower than the
    /// integrator would (`period` ≥ 1; default 1, every step). Open-loop rollouts
    /// ignore it.
    ///
    /// # Errors
    /// [`Error::Invalid`] naming `control_period` for 0.
    pub fn with_control_period(mut self, period: usize) -> Result<Self> {
        if period == 0 {
            return Err(Error::Invalid {
                name: "control_period",
                value: 0.0,
                rule: "must be at least 1 (steps between controller evaluations)".into(),
            });
        }
        self.control_period = period;
        Ok(self)
    }

    /// Steps between two evaluations of a closed loop's controller
    /// ([`with_control_period`](Self::with_control_period)).
    pub fn control_period(&self) -> usize {
        self.control_period
    }

    /// Length of the applied-controls buffer of a closed-loop rollout with `NU`
    /// inputs ([`rollout_closed_loop_recorded`]): `N·T·NU` (mode A, shape
    /// `(N, T, NU)`, row `k` the input held over step `k`) or `N·NU` (mode B, the
    /// input of the last step).
    pub fn controls_len(&self, input_dim: usize) -> usize {
        match self.output {
            Output::Trajectory => self.robots * self.steps * input_dim,
            Output::Final => self.robots * input_dim,
        }
    }

    /// Whether the cancellation flag ([`with_cancel`](Self::with_cancel)) is set.
    pub fn is_cancelled(&self) -> bool {
        self.cancel.is_some_and(|f| f.load(Ordering::Relaxed))
    }

    /// The cancellation flag, if any ([`with_cancel`](Self::with_cancel)).
    pub fn cancel_flag(&self) -> Option<&'a AtomicBool> {
        self.cancel
    }

    /// Number of robots `N`.
    pub fn robots(&self) -> usize {
        self.robots
    }
    /// Number of steps `T`.
    pub fn steps(&self) -> usize {
        self.steps
    }
    /// Step `dt`, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }
    /// The output mode.
    pub fn output(&self) -> Output {
        self.output
    }
    /// Whether the divergence check is on.
    pub fn finite_check(&self) -> bool {
        self.finite_check
    }
    /// The divergence check's state limit.
    pub fn state_limit(&self) -> f64 {
        self.state_limit
    }

    /// Rows of output per robot: `T + 1` for [`Output::Trajectory`], 1 for
    /// [`Output::Final`].
    pub fn rows_per_robot(&self) -> usize {
        match self.output {
            Output::Trajectory => self.steps.saturating_add(1),
            Output::Final => 1,
        }
    }

    /// The output shape for a model of `state_dim` `NX` states: `[N, T + 1, NX]`
    /// (trajectory) or `[N, NX]` (final).
    pub fn output_shape(&self, state_dim: usize) -> Vec<usize> {
        match self.output {
            Output::Trajectory => vec![self.robots, self.rows_per_robot(), state_dim],
            Output::Final => vec![self.robots, state_dim],
        }
    }

    /// The number of `f64` in the output, `N·(T + 1)·NX` or `N·NX`.
    ///
    /// # Errors
    /// [`Error::TooLarge`] naming `output` when the size overflows or exceeds
    /// `isize::MAX` bytes.
    pub fn output_len(&self, state_dim: usize) -> Result<usize> {
        let too_large = || Error::TooLarge {
            name: "output",
            bytes: (self.robots as u128)
                .saturating_mul(self.rows_per_robot() as u128)
                .saturating_mul(state_dim as u128)
                .saturating_mul(8),
            limit: isize::MAX as u128,
        };
        let len = self
            .robots
            .checked_mul(self.rows_per_robot())
            .and_then(|v| v.checked_mul(state_dim))
            .ok_or_else(too_large)?;
        if len.checked_mul(8).is_none_or(|b| b > isize::MAX as usize) {
            return Err(too_large());
        }
        Ok(len)
    }

    /// A zero-filled output buffer of [`output_len`](Self::output_len) values
    /// (dereferences to `[f64]`). Large ones are mapped on huge pages where the OS
    /// offers them (see [`OutputBuffer`]); either way the pages are first touched,
    /// in parallel, by the rollout that fills them.
    ///
    /// # Errors
    /// As [`output_len`](Self::output_len), and [`Error::TooLarge`] when the output
    /// exceeds the memory available ([`check_output_fits`]).
    pub fn zeroed_output(&self, state_dim: usize) -> Result<OutputBuffer> {
        let len = self.output_len(state_dim)?;
        check_output_fits(len)?;
        Ok(OutputBuffer::zeroed(len))
    }
}

/// A read-only view of `f64` values: a Rust slice, or memory that other threads may
/// write concurrently (read through relaxed atomic loads).
#[derive(Clone, Copy)]
pub(crate) struct Values<'a> {
    ptr: *const f64,
    len: usize,
    shared: bool,
    _borrow: PhantomData<&'a [f64]>,
}

// SAFETY: a `Values` is a read-only view like `&[f64]` (plain) or `&[AtomicU64]`
// (shared), both of which are `Send` and `Sync`; it never writes.
unsafe impl Send for Values<'_> {}
// SAFETY: as above.
unsafe impl Sync for Values<'_> {}

impl std::fmt::Debug for Values<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Values")
            .field("len", &self.len)
            .field("shared", &self.shared)
            .finish()
    }
}

impl<'a> Values<'a> {
    fn slice(values: &'a [f64]) -> Self {
        Self {
            ptr: values.as_ptr(),
            len: values.len(),
            shared: false,
            _borrow: PhantomData,
        }
    }

    /// # Safety
    /// As [`Controls::shared`].
    unsafe fn shared(ptr: *const f64, len: usize) -> Self {
        Self {
            ptr,
            len,
            shared: true,
            _borrow: PhantomData,
        }
    }

    fn len(&self) -> usize {
        self.len
    }

    /// Rows `0 .. count` of `N` values of every lane into `out`, lane `l`'s rows
    /// starting at value `at[l]`. On the AVX-512 and AVX2 levels, with 8 lanes,
    /// whole blocks move by vector loads and register transposes
    /// ([`transpose::rows_to_lanes`]); the rest (and everything on other levels)
    /// is read a row of all lanes at a time, one scalar load per value (volatile
    /// from the slice, relaxed atomic from shared memory), into the consecutive
    /// lanes of `out[r]`.
    ///
    /// # Panics
    /// If a lane's rows reach beyond the values (the rollout's shape checks rule
    /// it out), or `count` exceeds `out`.
    #[inline(always)]
    fn lanes_of_rows<R: Real, const N: usize, const ROWS: usize>(
        &self,
        level: Option<dispatch::Level>,
        at: &[usize; crate::lanes::MAX_LANES],
        count: usize,
        out: &mut [[R; N]; ROWS],
    ) {
        let n = count * N;
        for &start in &at[..R::LANES] {
            assert!(
                start <= self.len && n <= self.len - start,
                "read of {n} values at {start} beyond {}",
                self.len
            );
        }
        let tile = &mut out.as_flattened_mut()[..n];
        let rows: [*const f64; crate::lanes::MAX_LANES] =
            std::array::from_fn(|l| self.ptr.wrapping_add(at[l]));
        // SAFETY: each lane's `n` values are inside the buffer (asserted), which
        // others write, if at all, only through aligned 8-byte stores (`shared`'s
        // contract), or not at all (a slice).
        let done = unsafe { transpose::rows_to_lanes(level, &rows, tile) };
        /// The loop over the rest, compiled once per kind of load.
        #[inline(always)]
        fn fill<R: Real>(
            tile: &mut [R],
            at: &[usize; crate::lanes::MAX_LANES],
            done: usize,
            load: impl Fn(usize) -> f64,
        ) {
            for (c, v) in tile.iter_mut().enumerate().skip(done) {
                *v = R::from_fn(|l| load(at[l] + c));
            }
        }
        if self.shared {
            // SAFETY: every index is `at[l] + c < at[l] + n <= len`.
            fill(tile, at, done, |i| unsafe { self.load_shared(i) });
        } else {
            // Volatile: one scalar load per value, as from shared memory. Plain
            // loads became vector gathers, which took twice as long (measured on
            // AMD Zen, where gathers are microcoded).
            // SAFETY: as above, and `ptr .. ptr + len` is the slice `slice` was
            // built from, alive and unmodified for the borrow `'a`.
            fill(tile, at, done, |i| unsafe {
                self.ptr.add(i).read_volatile()
            });
        }
    }

    /// Where value `at[l] + ahead` is, for each of the first `lanes` lanes (the
    /// others null): addresses for [`transpose::Fetch`], never dereferenced, so
    /// they may lie past the end of the values.
    #[inline(always)]
    fn addresses(
        &self,
        at: &[usize; crate::lanes::MAX_LANES],
        lanes: usize,
        ahead: usize,
    ) -> [*const f64; crate::lanes::MAX_LANES] {
        std::array::from_fn(|l| {
            if l < lanes {
                self.ptr.wrapping_add(at[l] + ahead)
            } else {
                std::ptr::null()
            }
        })
    }

    /// Ask the CPU to fetch, for each of the first `lanes` lanes, the cache lines of
    /// values `at[l] + ahead .. at[l] + ahead + count` into its caches, without
    /// waiting for them: software prefetches, a hint that never faults, so lines past
    /// the end of the values are harmless (and the pointers are never dereferenced).
    /// On targets other than x86-64 it does nothing.
    #[inline(always)]
    fn prefetch(
        &self,
        at: &[usize; crate::lanes::MAX_LANES],
        lanes: usize,
        ahead: usize,
        count: usize,
    ) {
        for &start in &at[..lanes] {
            let first = self.ptr.wrapping_add(start + ahead);
            for line in (0..count).step_by(8) {
                transpose::prefetch(first.wrapping_add(line));
            }
        }
    }

    /// Copy `out.len()` values starting at value `at`.
    ///
    /// # Panics
    /// If the values reach beyond the buffer.
    #[inline]
    pub(crate) fn copy_flat(&self, at: usize, out: &mut [f64]) {
        self.copy_rows::<1>(at, out.as_chunks_mut::<1>().0);
    }

    /// Copy `rows.len()` rows of `N` values starting at value `at`.
    ///
    /// # Panics
    /// If the rows reach beyond the values (the rollout's shape checks rule it out).
    #[inline(always)]
    fn copy_rows<const N: usize>(&self, at: usize, rows: &mut [[f64; N]]) {
        let out = rows.as_flattened_mut();
        let n = out.len();
        assert!(
            at <= self.len && n <= self.len - at,
            "read of {n} values at {at} beyond {}",
            self.len
        );
        if self.shared {
            for (i, v) in out.iter_mut().enumerate() {
                // SAFETY: `at + i < at + n <= len`.
                *v = unsafe { self.load_shared(at + i) };
            }
        } else {
            // SAFETY: `ptr .. ptr + len` is the slice `slice` was built from, alive and
            // unmodified for the borrow `'a`; `at + n <= len`.
            out.copy_from_slice(unsafe { std::slice::from_raw_parts(self.ptr.add(at), n) });
        }
    }

    /// Value `i` of shared memory, by a relaxed atomic load.
    ///
    /// # Safety
    /// `i < len`, and the values are shared (`shared`'s contract makes
    /// `ptr .. ptr + len` valid, 8-byte aligned memory for the borrow, written by
    /// others, if at all, only through aligned 8-byte stores, so an atomic load of
    /// each element is sound).
    #[inline(always)]
    unsafe fn load_shared(&self, i: usize) -> f64 {
        debug_assert!(self.shared && i < self.len);
        // SAFETY: the caller's contract.
        f64::from_bits(unsafe { (*self.ptr.add(i).cast::<AtomicU64>()).load(Ordering::Relaxed) })
    }
}

/// Initial states as a flat row-major `(rows, NX)` buffer, `rows` = `N` (one state
/// per robot) or 1 (shared by every robot). Units are the model's state units.
#[derive(Debug, Clone, Copy)]
pub struct InitialStates<'a> {
    values: Values<'a>,
    rows: usize,
}

impl<'a> InitialStates<'a> {
    /// `values` of shape `(rows, NX)`, checked against the batch at the rollout call.
    pub fn new(values: &'a [f64], rows: usize) -> Self {
        Self {
            values: Values::slice(values),
            rows,
        }
    }
    /// `len` values at `ptr` of shape `(rows, NX)` that other threads may write while
    /// the rollout reads them (e.g. a NumPy array while the GIL is released): they are
    /// read through relaxed atomic loads, never as a slice.
    ///
    /// # Safety
    /// As [`Controls::shared`].
    pub unsafe fn shared(ptr: *const f64, len: usize, rows: usize) -> Self {
        Self {
            // SAFETY: the caller's contract is `Values::shared`'s.
            values: unsafe { Values::shared(ptr, len) },
            rows,
        }
    }
    /// Number of values.
    pub fn len(&self) -> usize {
        self.values.len()
    }
    /// Whether there are no values.
    pub fn is_empty(&self) -> bool {
        self.values.len() == 0
    }
    /// Leading dimension, `N` or 1.
    pub fn rows(&self) -> usize {
        self.rows
    }
    /// The `(robots, nx)` states, a shared single row repeated (shapes checked by
    /// the caller).
    pub(crate) fn broadcast(&self, robots: usize, nx: usize) -> Vec<f64> {
        let mut x = vec![0.0; robots * nx];
        for (n, row) in x.chunks_exact_mut(nx.max(1)).enumerate() {
            let at = if self.rows == 1 { 0 } else { n * nx };
            self.values.copy_flat(at, row);
        }
        x
    }
}

/// Open-loop controls as a flat row-major `(rows, steps, NU)` buffer: `rows` = `N` or
/// 1 (broadcast over robots), `steps` = `T` or 1 (held for every step). Units are the
/// model's input units; input `(n, k)` is held over `[k·dt, (k+1)·dt)`.
#[derive(Debug, Clone, Copy)]
pub struct Controls<'a> {
    values: Values<'a>,
    rows: usize,
    steps: usize,
}

impl Controls<'_> {
    /// Copy the input of robot `n` for step `k` (`nu` values, broadcast axes read at
    /// 0) into `out`.
    pub(crate) fn copy_input(&self, n: usize, k: usize, nu: usize, out: &mut [f64]) {
        let row = if self.rows == 1 { 0 } else { n };
        let step = if self.steps == 1 { 0 } else { k };
        self.values
            .copy_flat((row * self.steps + step) * nu, &mut out[..nu]);
    }
}

impl<'a> Controls<'a> {
    /// `values` of shape `(rows, steps, NU)`, checked against the batch at the
    /// rollout call.
    pub fn new(values: &'a [f64], rows: usize, steps: usize) -> Self {
        Self {
            values: Values::slice(values),
            rows,
            steps,
        }
    }
    /// `len` values at `ptr` of shape `(rows, steps, NU)` that other threads may write
    /// while the rollout reads them (e.g. a NumPy array while the GIL is released):
    /// each tile is read through relaxed atomic loads (or vector loads in inline
    /// assembly) when the engine reaches it and checked admissible then (see the
    /// [module docs](self#inputs-read-while-the-rollout-runs)).
    ///
    /// # Safety
    /// For the lifetime `'a`: `ptr` is non-null, 8-byte aligned and valid for reads of
    /// `len` consecutive `f64` (one allocation that is not freed); any concurrent
    /// writer writes whole, aligned 8-byte values (as NumPy does for float64); no
    /// Rust reference to the memory is used mutably meanwhile.
    pub unsafe fn shared(ptr: *const f64, len: usize, rows: usize, steps: usize) -> Self {
        Self {
            // SAFETY: the caller's contract is `Values::shared`'s.
            values: unsafe { Values::shared(ptr, len) },
            rows,
            steps,
        }
    }
    /// Number of values.
    pub fn len(&self) -> usize {
        self.values.len()
    }
    /// Whether there are no values.
    pub fn is_empty(&self) -> bool {
        self.values.len() == 0
    }
    /// Leading dimension, `N` or 1.
    pub fn rows(&self) -> usize {
        self.rows
    }
    /// Second dimension, `T` or 1.
    pub fn steps(&self) -> usize {
        self.steps
    }
}

/// Validated view of one rollout's buffers, shared by every path.
#[derive(Clone, Copy)]
pub(crate) struct Plan<'a> {
    pub steps: usize,
    pub dt: f64,
    pub trajectory: bool,
    /// Mode A's rows are written by streaming stores (a large output, see
    /// `transpose::Streamed`).
    pub stream: bool,
    pub finite_check: bool,
    pub state_limit: f64,
    pub cancel: Option<&'a AtomicBool>,
    pub initial: Values<'a>,
    pub initial_shared: bool,
    pub controls: Values<'a>,
    pub controls_shared_robots: bool,
    pub controls_shared_steps: bool,
    /// Values per control row (`T` or 1 steps times `NU`).
    pub control_row: usize,
    /// Steps between two evaluations of a closed loop's controller.
    pub control_period: usize,
    /// [`Batch::with_serial_below`].
    pub serial_below: Duration,
}

impl Plan<'_> {
    /// Output values per robot.
    #[inline]
    pub fn out_stride(&self, nx: usize) -> usize {
        if self.trajectory {
            (self.steps + 1) * nx
        } else {
            nx
        }
    }
    /// Recorded control values per robot: `T·NU` (mode A) or `NU` (mode B).
    #[inline]
    pub fn control_stride(&self, nu: usize) -> usize {
        if self.trajectory { self.steps * nu } else { nu }
    }
    #[inline]
    pub fn cancelled(&self) -> bool {
        self.cancel.is_some_and(|f| f.load(Ordering::Relaxed))
    }
    /// Offset of robot `n`'s initial state in the initial values.
    #[inline]
    pub fn initial_offset(&self, n: usize, nx: usize) -> usize {
        if self.initial_shared { 0 } else { n * nx }
    }
    /// Offset of control `(n, k)` in the control values.
    #[inline]
    pub fn control_offset(&self, n: usize, k: usize, nu: usize) -> usize {
        let row = if self.controls_shared_robots { 0 } else { n };
        let step = if self.controls_shared_steps { 0 } else { k };
        row * self.control_row + step * nu
    }
}

fn shape_error(name: &'static str, expected: String, got: String) -> Error {
    Error::Shape {
        name,
        expected,
        got,
    }
}

fn validate<'a>(
    batch: &Batch<'a>,
    nx: usize,
    nu: usize,
    models: usize,
    initial: InitialStates<'a>,
    controls: Option<Controls<'a>>,
    output: usize,
) -> Result<Plan<'a>> {
    let (n, t) = (batch.robots, batch.steps);
    check::time_step(batch.dt)?;
    if models != 1 && models != n {
        return Err(shape_error(
            "models",
            format!("({n},) or (1,)"),
            format!("({models},)"),
        ));
    }
    if initial.rows != 1 && initial.rows != n {
        return Err(shape_error(
            "initial_states",
            format!("({n}, {nx}) or (1, {nx})"),
            format!("({}, {nx})", initial.rows),
        ));
    }
    if initial.rows.checked_mul(nx) != Some(initial.values.len()) {
        return Err(shape_error(
            "initial_states",
            format!("({}, {nx}) = {} values", initial.rows, initial.rows * nx),
            format!("{} values", initial.values.len()),
        ));
    }
    let (controls_values, shared_robots, shared_steps, control_row) = match controls {
        None => (Values::slice(&[]), true, true, 0),
        Some(c) => {
            if (c.rows != 1 && c.rows != n) || (c.steps != 1 && c.steps != t) {
                return Err(shape_error(
                    "controls",
                    format!("({n} or 1, {t} or 1, {nu})"),
                    format!("({}, {}, {nu})", c.rows, c.steps),
                ));
            }
            let row = c.steps.checked_mul(nu);
            let len = row.and_then(|r| r.checked_mul(c.rows));
            if len != Some(c.values.len()) {
                return Err(shape_error(
                    "controls",
                    format!(
                        "({}, {}, {nu}) = {} values",
                        c.rows,
                        c.steps,
                        c.rows as u128 * c.steps as u128 * nu as u128
                    ),
                    format!("{} values", c.values.len()),
                ));
            }
            // With T = 0 no control is ever read, so an empty steps axis is fine.
            (c.values, c.rows == 1, c.steps == 1, row.unwrap_or(0))
        }
    };
    let expected = batch.output_len(nx)?;
    if output != expected {
        let shape = batch
            .output_shape(nx)
            .iter()
            .map(usize::to_string)
            .collect::<Vec<_>>()
            .join(", ");
        return Err(shape_error(
            "output",
            format!("({shape}) = {expected} values"),
            format!("{output} values"),
        ));
    }
    Ok(Plan {
        steps: t,
        dt: batch.dt,
        trajectory: batch.output == Output::Trajectory,
        stream: batch.output == Output::Trajectory
            && transpose::streams(expected.saturating_mul(size_of::<f64>())),
        finite_check: batch.finite_check,
        state_limit: batch.state_limit,
        cancel: batch.cancel,
        initial: initial.values,
        initial_shared: initial.rows == 1,
        controls: controls_values,
        controls_shared_robots: shared_robots,
        controls_shared_steps: shared_steps,
        control_row,
        control_period: batch.control_period,
        serial_below: batch.serial_below,
    })
}

/// Outputs from this size on (64 MiB) are checked against the memory available
/// ([`check_output_fits`]). Reading it (`/proc/meminfo`) took 10–20 µs, half of
/// a small rollout's call from Python; an output smaller than this is no risk
/// worth that on a machine that runs the rollout at all.
pub const CHECK_FITS_FROM_BYTES: usize = 64 << 20;

/// Memory the OS reports as available for new allocations, in bytes (Linux:
/// `MemAvailable` of `/proc/meminfo`); `None` where it cannot be read.
pub fn available_memory_bytes() -> Option<u64> {
    let meminfo = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = meminfo.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    kib.checked_mul(1024)
}

/// Refuse up front an output of `values` `f64`s that would not fit in the memory the OS
/// reports available ([`available_memory_bytes`]): better a clear error giving the
/// size than a process killed half-way through the rollout. Outputs under
/// [`CHECK_FITS_FROM_BYTES`] pass unchecked.
///
/// # Errors
/// [`Error::TooLarge`] naming `output`, with the bytes needed and the bytes available.
pub fn check_output_fits(values: usize) -> Result<()> {
    let bytes = values as u128 * 8;
    if bytes < CHECK_FITS_FROM_BYTES as u128 {
        return Ok(());
    }
    match available_memory_bytes() {
        Some(available) if bytes > u128::from(available) => Err(Error::TooLarge {
            name: "output",
            bytes,
            limit: u128::from(available),
        }),
        _ => Ok(()),
    }
}

/// Run `task(first_robot, output_chunk, recorded_controls)` over chunks of
/// [`task_robots`] robots and return the error of the lowest-numbered robot's chunk,
/// if any (an interruption wins over other errors, so Ctrl-C always reads as such).
///
/// Unless the batch is large, its first robots run first, on the calling thread
/// and timed ([`probe_robots`]); if the rest would take less than
/// [`Plan::serial_below`] at that pace it stays on this thread, otherwise its
/// chunks go to rayon's pool in parallel (see [`Batch::with_serial_below`]). Every
/// robot runs either way.
pub(crate) fn for_each_chunk<F>(
    plan: &Plan<'_>,
    nx: usize,
    nu: usize,
    output: &mut [f64],
    controls: Option<&mut [f64]>,
    task: F,
) -> Result<()>
where
    F: Fn(usize, &mut [f64], Option<&mut [f64]>) -> Result<()> + Sync,
{
    let stride = plan.out_stride(nx);
    if stride == 0 {
        return Ok(());
    }
    let robots = output.len() / stride;
    let threads = available_threads();
    let ustride = plan.control_stride(nu);
    let controls = controls.filter(|_| ustride > 0);
    let run = |first: usize, chunk: &mut [f64], rec: Option<&mut [f64]>| {
        task(first, chunk, rec).err().map(|e| (first, e))
    };
    if threads <= 1 || robots <= 8 {
        // One thread or one block of lanes: nothing to share out.
        return run(0, output, controls).map_or(Ok(()), |(_, e)| Err(e));
    }
    let large = robots.saturating_mul(plan.steps.max(1)) >= PROBE_UP_TO_ROBOT_STEPS;
    if large || plan.serial_below.is_zero() {
        return in_parallel(plan, stride, ustride, 0, output, controls, &run, threads)
            .map_or(Ok(()), |(_, e)| Err(e));
    }
    let probe = probe_robots(robots, plan.steps);
    let (head, rest) = output.split_at_mut(probe * stride);
    let (rec_head, rec_rest) = match controls {
        Some(c) => {
            let (a, b) = c.split_at_mut(probe * ustride);
            (Some(a), Some(b))
        }
        None => (None, None),
    };
    let start = Instant::now();
    let first = run(0, head, rec_head);
    let left = start.elapsed().as_secs_f64() * (robots - probe) as f64 / probe as f64;
    let later = if left < plan.serial_below.as_secs_f64() {
        run(probe, rest, rec_rest)
    } else {
        in_parallel(plan, stride, ustride, probe, rest, rec_rest, &run, threads)
    };
    earliest(first, later).map_or(Ok(()), |(_, e)| Err(e))
}

/// Robots of a batch of `robots` (more than 8) advanced `steps` steps that time it
/// ([`Batch::with_serial_below`]): a sixteenth of the batch, at most about
/// [`PROBE_ROBOT_STEPS`] robot-steps, a multiple of 8 and at least 8, fewer than
/// `robots`. A probe of one block alone overestimated short rollouts' pace by 5×:
/// a block's set-up (its parameters, a method's constants) is a share of 80
/// robot-steps that 640 do not see.
fn probe_robots(robots: usize, steps: usize) -> usize {
    let by_work = PROBE_ROBOT_STEPS / steps.max(1) / 8 * 8;
    (robots / 16 / 8 * 8)
        .min(by_work)
        .max(8)
        .min((robots - 1) / 8 * 8)
}

/// [`for_each_chunk`]'s robots from `first` on, in chunks of [`task_robots`]
/// robots on rayon's pool; the earliest error as [`earliest`] picks it.
#[allow(clippy::too_many_arguments)]
fn in_parallel<F>(
    plan: &Plan<'_>,
    stride: usize,
    ustride: usize,
    first: usize,
    output: &mut [f64],
    controls: Option<&mut [f64]>,
    run: &F,
    threads: usize,
) -> Option<(usize, Error)>
where
    F: Fn(usize, &mut [f64], Option<&mut [f64]>) -> Option<(usize, Error)> + Sync,
{
    let robots = output.len() / stride;
    let per_task = task_robots(robots, plan.steps, threads);
    if rayon::current_thread_index().is_none()
        && robots.div_ceil(per_task) <= team::MAX_CHUNKS
        && let Some(team) = team::shared()
    {
        return on_shared_team(
            team,
            per_task,
            (stride, ustride),
            first,
            output,
            controls,
            run,
        );
    }
    let chunks: Vec<&mut [f64]> = output.chunks_mut(per_task * stride).collect();
    let recorded: Vec<Option<&mut [f64]>> = match controls {
        Some(c) => c.chunks_mut(per_task * ustride).map(Some).collect(),
        None => (0..chunks.len()).map(|_| None).collect(),
    };
    chunks
        .into_par_iter()
        .zip(recorded)
        .enumerate()
        .map(|(i, (chunk, rec))| run(first + i * per_task, chunk, rec))
        .reduce(|| None, earliest)
}

/// [`in_parallel`] on the global pool's [`team::shared`] team, from a caller
/// outside every pool: chunks of `per_task` robots claimed by the caller and the
/// helpers awake, the caller starting at once (see [`team::shared`] for why). While
/// another thread's rollout runs on the team, this one runs on the calling thread
/// alone (its share of the cores; waiting for the team would be longer).
fn on_shared_team<F>(
    team: &'static team::Team,
    per_task: usize,
    (stride, ustride): (usize, usize),
    first: usize,
    output: &mut [f64],
    mut controls: Option<&mut [f64]>,
    run: &F,
) -> Option<(usize, Error)>
where
    F: Fn(usize, &mut [f64], Option<&mut [f64]>) -> Option<(usize, Error)> + Sync,
{
    let robots = output.len() / stride;
    let ran = {
        let out = team::SharedMut::new(&mut *output);
        let rec = controls.as_deref_mut().map(team::SharedMut::new);
        let failed = std::sync::Mutex::new(None);
        let job = |i: usize| {
            let start = i * per_task;
            let count = per_task.min(robots - start);
            // SAFETY: the team runs each chunk index once, and chunks cover
            // disjoint robots, so no two pieces overlap.
            let chunk = unsafe { out.slice(start * stride, count * stride) };
            // SAFETY: as above, for the recorded controls.
            let rec = rec
                .as_ref()
                .map(|r| unsafe { r.slice(start * ustride, count * ustride) });
            if let Some(e) = run(first + start, chunk, rec) {
                let mut earliest_yet = failed
                    .lock()
                    .unwrap_or_else(std::sync::PoisonError::into_inner);
                *earliest_yet = earliest(earliest_yet.take(), Some(e));
            }
        };
        team.try_run_shared(robots.div_ceil(per_task), &job)
            .then(|| {
                failed
                    .into_inner()
                    .unwrap_or_else(std::sync::PoisonError::into_inner)
            })
    };
    match ran {
        Some(failure) => failure,
        None => run(first, output, controls),
    }
}

/// The error to report of two chunks' (first robot, error): an interruption first,
/// else the lower robots' chunk's, so the result does not depend on which thread
/// finished first.
pub(crate) fn earliest(
    a: Option<(usize, Error)>,
    b: Option<(usize, Error)>,
) -> Option<(usize, Error)> {
    match (a, b) {
        (None, x) | (x, None) => x,
        (Some(a), Some(b)) => {
            let a_int = matches!(a.1, Error::Interrupted);
            let b_int = matches!(b.1, Error::Interrupted);
            Some(if a_int != b_int {
                if a_int { a } else { b }
            } else if a.0 <= b.0 {
                a
            } else {
                b
            })
        }
    }
}

/// The error for control `(robot, step)` refused by the model's
/// [`check_input`](Dynamics::check_input): `controls[n, k]` in the controls' own
/// coordinates (0 along a broadcast axis).
pub(crate) fn inadmissible(plan: &Plan<'_>, robot: usize, step: usize, e: Error) -> Error {
    let n = if plan.controls_shared_robots {
        0
    } else {
        robot
    };
    let k = if plan.controls_shared_steps { 0 } else { step };
    Error::Invalid {
        name: "controls",
        value: match e {
            Error::NotFinite { value, .. }
            | Error::NotPositive { value, .. }
            | Error::Negative { value, .. }
            | Error::OutOfRange { value, .. }
            | Error::Invalid { value, .. }
            | Error::Saturated { value, .. } => value,
            _ => f64::NAN,
        },
        rule: format!("row [{n}, {k}] is not admissible: {e}"),
    }
}

/// The likely cause of a divergence, for [`Error::NonFiniteState`].
fn divergence_cause(
    plan: &Plan<'_>,
    method: &str,
    model_rate: Option<f64>,
    controller_rate: Option<f64>,
) -> String {
    let mut cause = format!(
        "NaN, infinite or beyond the state limit {:e}; likely causes: ",
        plan.state_limit
    );
    if let Some(rate) = controller_rate {
        cause += &format!(
            "the closed loop is too fast for dt = {} s with {method} (controller rate {rate} 1/s, rate·dt = {:.3}), or ",
            plan.dt,
            rate * plan.dt
        );
    }
    match model_rate {
        Some(rate) => {
            cause += &format!(
                "dt = {} s too large for the model (fastest rate {rate} 1/s, rate·dt =                  {:.3}) at the states reached, or ",
                plan.dt,
                rate * plan.dt
            )
        }
        None => cause += &format!("dt = {} s too large for the dynamics, or ", plan.dt),
    }
    cause + "an extreme input, initial state or parameter"
}

/// Fill in the cause of a divergence reported by the engine.
fn with_cause(result: Result<()>, cause: impl FnOnce() -> String) -> Result<()> {
    match result {
        Err(Error::NonFiniteState {
            robot,
            step,
            component,
            value,
            ..
        }) => Err(Error::NonFiniteState {
            robot,
            step,
            component,
            value,
            cause: cause(),
        }),
        other => other,
    }
}

/// The largest [`fastest_rate`](Dynamics::fastest_rate) among `models`.
fn fastest_model_rate<M: Dynamics<NX, NU>, const NX: usize, const NU: usize>(
    models: &[M],
) -> Option<f64> {
    models
        .iter()
        .filter_map(Dynamics::fastest_rate)
        .reduce(f64::max)
}

/// Shapes, `dt`, memory, and every model stable at `dt` under `S`.
pub(crate) fn prepare<'a, M, S, const NX: usize, const NU: usize>(
    models: &[M],
    batch: &Batch<'a>,
    initial: InitialStates<'a>,
    controls: Option<Controls<'a>>,
    output: usize,
) -> Result<Plan<'a>>
where
    M: Dynamics<NX, NU>,
    S: FixedStep<M, NX, NU> + Default,
{
    let plan = validate(batch, NX, NU, models.len(), initial, controls, output)?;
    models
        .iter()
        .try_for_each(|m| check_stable_step(S::default(), m, plan.dt))?;
    Ok(plan)
}

/// Open-loop rollout of `N` robots with `method`, on the SIMD path for every model
/// and method (see the [module docs](self#one-engine-for-every-model)).
///
/// - `models`: `[M; N]` (one per robot, e.g. Monte Carlo over constants) or `[M; 1]`.
/// - `initial`: `(N | 1, NX)` states; `controls`: `(N | 1, T | 1, NU)` inputs.
/// - `output`: `(N, T + 1, NX)` or `(N, NX)` per [`Batch::output`], overwritten.
///
/// # Errors
/// [`Error::Shape`] for a buffer of the wrong size (naming it, expected vs given),
/// [`Error::StepTooLarge`] for a model that is unstable at `dt`, [`Error::TooLarge`],
/// [`Error::Invalid`] naming `controls[n, k]` for an inadmissible control,
/// [`Error::Interrupted`], [`Error::NonFiniteState`] as in the
/// [module policy](self#policy).
pub fn rollout<M, S, const NX: usize, const NU: usize>(
    method: S,
    models: &[M],
    initial: InitialStates<'_>,
    controls: Controls<'_>,
    batch: &Batch<'_>,
    output: &mut [f64],
) -> Result<()>
where
    M: Dynamics<NX, NU>,
    S: FixedStep<M, NX, NU> + Default,
{
    open_loop::<M, S, Lanes<8>, NX, NU>(method, models, initial, controls, batch, output)
}

/// Open-loop rollout on the scalar path: one robot at a time in `f64`, every
/// function the standard library's (the textbook evaluation the SIMD path is tested
/// against). Arguments, layout and errors as [`rollout`].
///
/// # Errors
/// As [`rollout`].
pub fn rollout_scalar<M, S, const NX: usize, const NU: usize>(
    method: S,
    models: &[M],
    initial: InitialStates<'_>,
    controls: Controls<'_>,
    batch: &Batch<'_>,
    output: &mut [f64],
) -> Result<()>
where
    M: Dynamics<NX, NU>,
    S: FixedStep<M, NX, NU> + Default,
{
    open_loop::<M, S, f64, NX, NU>(method, models, initial, controls, batch, output)
}

fn open_loop<M, S, R, const NX: usize, const NU: usize>(
    _method: S,
    models: &[M],
    initial: InitialStates<'_>,
    controls: Controls<'_>,
    batch: &Batch<'_>,
    output: &mut [f64],
) -> Result<()>
where
    M: Dynamics<NX, NU>,
    S: FixedStep<M, NX, NU> + Default,
    R: Real,
{
    let plan = prepare::<M, S, NX, NU>(models, batch, initial, Some(controls), output.len())?;
    let job: Job<'_, M, S, NoController> = Job {
        models,
        inputs: Inputs::Open,
        plan: &plan,
        method: PhantomData,
    };
    let result = if R::LANES == 1 {
        engine::run_scalar::<M, S, NoController, NX, NU>(&job, output, None)
    } else {
        engine::run_lanes::<M, S, NoController, NX, NU>(
            &job,
            output,
            None,
            dispatch::Level::detect(),
        )
    };
    with_cause(result, || {
        divergence_cause(&plan, S::NAME, fastest_model_rate(models), None)
    })
}

/// A batch's robots kept in lanes between the calls of a
/// [`Policy`](crate::policy::Policy) (see [`crate::policy::rollout_policy`]): built
/// once, with every up-front check of [`rollout`], then advanced one held-input
/// segment at a time on the SIMD path.
pub(crate) struct Stepper<'m, 'a, M, S, const NX: usize, const NU: usize>
where
    M: Dynamics<NX, NU> + 'm,
    S: FixedStep<M, NX, NU>,
{
    plan: Plan<'a>,
    models: &'m [M],
    resident: engine::AnyResident<'m, M, S, NX, NU>,
}

impl<'m, 'a, M, S, const NX: usize, const NU: usize> Stepper<'m, 'a, M, S, NX, NU>
where
    M: Dynamics<NX, NU> + 'm,
    S: FixedStep<M, NX, NU> + Default,
{
    /// Validate as [`rollout`] does (without controls) and gather every block.
    ///
    /// # Errors
    /// As [`rollout`]'s up-front checks.
    pub(crate) fn new(
        models: &'m [M],
        batch: &Batch<'a>,
        initial: InitialStates<'a>,
        output: usize,
    ) -> Result<Self> {
        let plan = prepare::<M, S, NX, NU>(models, batch, initial, None, output)?;
        let resident =
            engine::AnyResident::new(models, &plan, batch.robots, dispatch::Level::detect());
        Ok(Self {
            plan,
            models,
            resident,
        })
    }

    /// Run `body` with `advance(inputs, k0, seg, states, output)`, which advances
    /// every robot over steps `k0 .. k0 + seg` with `inputs` `(N, NU)` held; the new
    /// states go to `states` `(N, NX)` and, in mode A, to rows `k0 + 1 ..= k0 + seg`
    /// of `output` `(N, T + 1, NX)`. The segments run on a team of the pool's
    /// threads (see `rollout/team.rs`); `body` runs on the calling thread.
    ///
    /// `advance` fails with [`Error::Interrupted`] or [`Error::NonFiniteState`]
    /// with its likely cause.
    pub(crate) fn serve<T>(&mut self, body: impl FnOnce(&mut Advance<'_>) -> T) -> T {
        let (plan, models) = (&self.plan, self.models);
        self.resident.serve(plan, |segments| {
            let mut advance = |inputs: &[f64], k0, seg, states: &mut [f64], output: &mut [f64]| {
                let trajectory = plan.trajectory.then_some(output);
                with_cause(
                    segments.advance(inputs, k0, seg, states, trajectory),
                    || divergence_cause(plan, S::NAME, fastest_model_rate(models), None),
                )
            };
            body(&mut advance)
        })
    }
}

/// The segment step a [`Stepper`] lends its body:
/// `(inputs, k0, seg, states, output)`.
pub(crate) type Advance<'a> =
    dyn FnMut(&[f64], usize, usize, &mut [f64], &mut [f64]) -> Result<()> + 'a;

/// Closed-loop rollout: at the start of step `k` (time `t = k·dt`, s) robot `n`'s
/// input is `controller`'s law at its state `x_k`, held over the step; on the SIMD
/// path for every model, method and controller.
///
/// `models` `[M; N | 1]`, `initial` `(N | 1, NX)`, `output` as in [`rollout`].
///
/// # Errors
/// As [`rollout`]; [`Error::StepTooLarge`] also when the controller's
/// [`closed_loop_rate`](Controller::closed_loop_rate) makes the sampled loop unstable
/// at `dt` ([`check_stable_closed_loop`]).
pub fn rollout_closed_loop<M, S, C, const NX: usize, const NU: usize>(
    method: S,
    models: &[M],
    controller: &C,
    initial: InitialStates<'_>,
    batch: &Batch<'_>,
    output: &mut [f64],
) -> Result<()>
where
    M: Dynamics<NX, NU>,
    S: FixedStep<M, NX, NU> + Default,
    C: Controller<NX, NU>,
{
    closed_loop::<M, S, C, Lanes<8>, NX, NU>(
        method, models, controller, initial, batch, output, None,
    )
}

/// [`rollout_closed_loop`] that also writes the inputs it applied into `controls`:
/// shape `(N, T, NU)` in mode A (row `k` the input held over step `k`, in the
/// model's input units), `(N, NU)` in mode B (the last step's input); length
/// [`Batch::controls_len`]. They are the values the integrator used, bit for bit.
///
/// # Errors
/// As [`rollout_closed_loop`]; [`Error::Shape`] naming `controls` for a buffer of
/// the wrong length.
pub fn rollout_closed_loop_recorded<M, S, C, const NX: usize, const NU: usize>(
    method: S,
    models: &[M],
    controller: &C,
    initial: InitialStates<'_>,
    batch: &Batch<'_>,
    output: &mut [f64],
    controls: &mut [f64],
) -> Result<()>
where
    M: Dynamics<NX, NU>,
    S: FixedStep<M, NX, NU> + Default,
    C: Controller<NX, NU>,
{
    check_controls_len(batch, NU, controls.len())?;
    closed_loop::<M, S, C, Lanes<8>, NX, NU>(
        method,
        models,
        controller,
        initial,
        batch,
        output,
        Some(controls),
    )
}

/// The applied-controls buffer must hold [`Batch::controls_len`] values.
pub(crate) fn check_controls_len(batch: &Batch<'_>, nu: usize, len: usize) -> Result<()> {
    let expected = batch.controls_len(nu);
    if len != expected {
        let shape = match batch.output {
            Output::Trajectory => format!("({}, {}, {nu})", batch.robots, batch.steps),
            Output::Final => format!("({}, {nu})", batch.robots),
        };
        return Err(shape_error(
            "controls",
            format!("{shape} = {expected} values"),
            format!("{len} values"),
        ));
    }
    Ok(())
}

/// Closed-loop rollout on the scalar path (as [`rollout_scalar`]); arguments, layout
/// and errors as [`rollout_closed_loop`].
///
/// # Errors
/// As [`rollout_closed_loop`].
pub fn rollout_closed_loop_scalar<M, S, C, const NX: usize, const NU: usize>(
    method: S,
    models: &[M],
    controller: &C,
    initial: InitialStates<'_>,
    batch: &Batch<'_>,
    output: &mut [f64],
) -> Result<()>
where
    M: Dynamics<NX, NU>,
    S: FixedStep<M, NX, NU> + Default,
    C: Controller<NX, NU>,
{
    closed_loop::<M, S, C, f64, NX, NU>(method, models, controller, initial, batch, output, None)
}

fn closed_loop<M, S, C, R, const NX: usize, const NU: usize>(
    method: S,
    models: &[M],
    controller: &C,
    initial: InitialStates<'_>,
    batch: &Batch<'_>,
    output: &mut [f64],
    controls: Option<&mut [f64]>,
) -> Result<()>
where
    M: Dynamics<NX, NU>,
    S: FixedStep<M, NX, NU> + Default,
    C: Controller<NX, NU>,
    R: Real,
{
    let plan = prepare::<M, S, NX, NU>(models, batch, initial, None, output.len())?;
    models
        .iter()
        .try_for_each(|m| check_stable_closed_loop(method, m, controller, plan.dt))?;
    let job = Job {
        models,
        inputs: Inputs::Closed(controller),
        plan: &plan,
        method: PhantomData::<S>,
    };
    let result = if R::LANES == 1 {
        engine::run_scalar::<M, S, C, NX, NU>(&job, output, controls)
    } else {
        engine::run_lanes::<M, S, C, NX, NU>(&job, output, controls, dispatch::Level::detect())
    };
    with_cause(result, || {
        divergence_cause(
            &plan,
            S::NAME,
            fastest_model_rate(models),
            controller.closed_loop_rate(),
        )
    })
}

/// The SIMD instruction set the rollout engine uses on this CPU: `"avx512f"`,
/// `"avx2"` or `"portable"` (detected once at run time; no build flags needed). A
/// build whose target CPU already has AVX2 or AVX-512 (`-C target-cpu=native`)
/// compiles that level as its baseline and never reports a lower one; a build with
/// `--cfg diffdrive_no_avx512` never reports `"avx512f"`.
pub fn simd_level() -> &'static str {
    dispatch::Level::detect().name()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Rk4;
    use crate::integrate::Controller;
    use crate::lanes::{Gather, SinCos};

    #[test]
    fn probes_are_a_sixteenth_of_the_batch_within_their_bounds() {
        assert_eq!(probe_robots(9, 10), 8);
        assert_eq!(probe_robots(16, 10), 8);
        assert_eq!(probe_robots(1024, 10), 64);
        assert_eq!(probe_robots(1030, 10), 64);
        assert_eq!(probe_robots(10_000, 50), 160);
        assert_eq!(probe_robots(4096, 1000), 8);
        assert_eq!(probe_robots(100, 0), 8);
        for robots in 9..300 {
            for steps in [0, 1, 10, 100, 5000] {
                let p = probe_robots(robots, steps);
                assert!(
                    p >= 8 && p < robots && p.is_multiple_of(8),
                    "{robots} x {steps}: {p}"
                );
            }
        }
    }

    /// A test model of the engine's own (the engine imports no library model): a
    /// unicycle whose speed follows its command with a per-robot lag, so it has a
    /// heading, parameters gathered into lanes and a select.
    struct Lagged {
        lag: f64,
    }

    impl Dynamics<4, 2> for Lagged {
        type Params<'a, R: Real> = R;
        const HEADING: Option<usize> = Some(2);
        fn params<'a, R: Real>(g: &Gather<'a, Self>) -> R {
            g.get(|m| 1.0 / m.lag)
        }
        fn eval<R: Real>(rate: &R, x: &[R; 4], u: &[R; 2], h: &SinCos<R>) -> [R; 4] {
            let brake = R::select(x[3].gt(R::splat(1.0)), R::splat(0.5), R::splat(0.0));
            [
                x[3] * h.cos,
                x[3] * h.sin,
                u[1],
                (u[0] - x[3]) * *rate - brake,
            ]
        }
    }

    /// Steer towards a per-robot heading, with a speed set by the time.
    struct Steer;

    impl Controller<4, 2> for Steer {
        type Params<'a, R: Real> = R;
        const HEADING: Option<usize> = Some(2);
        fn params<R: Real>(&self, robots: &[usize]) -> R {
            R::from_fn(|l| 0.1 * robots[l] as f64)
        }
        fn eval<R: Real>(&self, goal: &R, t: f64, x: &[R; 4], h: &SinCos<R>) -> [R; 2] {
            [
                R::splat(0.5 + 0.1 * t.sin()),
                (*goal - x[2]) * 2.0 + h.sin * 0.01,
            ]
        }
        fn closed_loop_rate(&self) -> Option<f64> {
            Some(2.0)
        }
    }

    /// Every instruction set and lane width computes the same bits (the lanes use no
    /// fused multiply-add), here open and closed loop with a remainder block.
    // Miri perturbs the last bits of each libm call (the controller's `t.sin()`) at
    // random, so bit equality between two runs means nothing there; the memory
    // checks of these paths are the other tests' (and tests/miri.rs).
    #[test]
    #[cfg_attr(
        miri,
        ignore = "Miri randomises libm rounding; bit equality is not testable"
    )]
    fn every_instruction_set_and_width_gives_the_same_bits() {
        let (n, t) = (13, 70);
        let x0: Vec<f64> = (0..4 * n).map(|i| 0.3 * (0.7 * i as f64).sin()).collect();
        let u: Vec<f64> = (0..2 * n * t)
            .map(|i| 1.0 + (0.37 * i as f64).sin())
            .collect();
        let models: Vec<Lagged> = (0..n)
            .map(|k| Lagged {
                lag: 0.1 + 0.01 * k as f64,
            })
            .collect();
        let batch = Batch::new(n, t, 0.01, Output::Trajectory).unwrap();
        let len = batch.output_len(4).unwrap();
        fn go<R: Real, C: Controller<4, 2>>(
            models: &[Lagged],
            inputs: Inputs<'_, C>,
            plan: &Plan<'_>,
            level: dispatch::Level,
            len: usize,
        ) -> Vec<f64> {
            let mut out = vec![0.0; len];
            let job = Job {
                models,
                inputs,
                plan,
                method: PhantomData::<Rk4>,
            };
            engine::run_with::<Lagged, Rk4, C, R, 4, 2>(&job, &mut out, None, level).unwrap();
            out
        }
        let open = validate(
            &batch,
            4,
            2,
            n,
            InitialStates::new(&x0, n),
            Some(Controls::new(&u, n, t)),
            len,
        )
        .unwrap();
        let closed = validate(&batch, 4, 2, n, InitialStates::new(&x0, n), None, len).unwrap();
        let mut results = Vec::new();
        for level in dispatch::Level::available() {
            let o8 = go::<Lanes<8>, NoController>(&models, Inputs::Open, &open, level, len);
            let o16 = go::<Lanes<16>, NoController>(&models, Inputs::Open, &open, level, len);
            let c8 = go::<Lanes<8>, _>(&models, Inputs::Closed(&Steer), &closed, level, len);
            let c16 = go::<Lanes<16>, _>(&models, Inputs::Closed(&Steer), &closed, level, len);
            let o1 = go::<Lanes<1>, NoController>(&models, Inputs::Open, &open, level, len);
            let c1 = go::<Lanes<1>, _>(&models, Inputs::Closed(&Steer), &closed, level, len);
            assert!(o8 == o16, "{level:?}: 16 lanes differ from 8 (open loop)");
            assert!(c8 == c16, "{level:?}: 16 lanes differ from 8 (closed loop)");
            assert!(o8 == o1, "{level:?}: 1 lane differs from 8 (open loop)");
            assert!(c8 == c1, "{level:?}: 1 lane differs from 8 (closed loop)");
            assert!(o8.iter().all(|v| v.is_finite()) && o8 != c8);
            results.push((level, o8, c8));
        }
        for (level, o, c) in &results[1..] {
            assert!(
                o == &results[0].1 && c == &results[0].2,
                "{level:?} differs from {:?}",
                results[0].0
            );
        }
        // The scalar path agrees to rounding.
        let mut scalar = vec![0.0; len];
        let job = Job {
            models: &models[..],
            inputs: Inputs::<NoController>::Open,
            plan: &open,
            method: PhantomData::<Rk4>,
        };
        engine::run_scalar::<Lagged, Rk4, NoController, 4, 2>(&job, &mut scalar, None).unwrap();
        let worst = scalar
            .iter()
            .zip(&results[0].1)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-12, "{worst:e}");
    }
}
