//! Batched rollouts of many robots, open and closed loop (see [models](crate::models),
//! integration; the benchmark workloads W1–W3 are in `doc/benchmarks.md`).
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
//! - Everything is validated before any work starts: shapes give
//!   [`Error::Shape`] naming the buffer with the expected and the given shape, `dt`
//!   goes through [`check::time_step`] and, for every model, through
//!   [`check_stable_step`] (a step past the method's stability bound for the model's
//!   [`fastest_rate`](Dynamics::fastest_rate) is an [`Error::StepTooLarge`]), an
//!   output too large to address gives [`Error::TooLarge`]. No input can make a
//!   rollout panic.
//! - Work is split over robots with rayon in fixed chunks of [`ROBOTS_PER_TASK`]
//!   robots. Each robot's arithmetic depends only on its own inputs, never on the
//!   chunking or the thread count, so results are bit-identical whatever the pool.
//! - Nothing is allocated inside the time loop; peak memory is the output plus a
//!   small constant per thread. The output is written by the threads that compute
//!   it, so fresh memory (e.g. from [`Batch::zeroed_output`], on huge pages where
//!   the OS offers them, or `numpy.zeros`) is first touched in parallel.
//! - Optional: a cancellation flag ([`Batch::with_cancel`]) checked every
//!   [`CANCEL_CHECK_STEPS`] steps returns [`Error::Interrupted`]; a finite check
//!   ([`Batch::with_finite_check`]) returns [`Error::NonFiniteState`] for the
//!   lowest-numbered robot whose state turned NaN or infinite, at the first such
//!   step. On any error the output's contents are unspecified.
//!
//! # Fast kernels
//! [`rollout`] and [`rollout_closed_loop`] route `Unicycle` + [`Rk4`] (open loop, and
//! closed loop under `HandTracker<CircleReference>`) and `CoupledDrive` + [`Rk4`] to
//! structure-of-arrays SIMD kernels, blocks of 8 robots in lock-step (16 for the
//! tracker on AVX-512), compiled for AVX-512, AVX2 and the build's baseline (SSE2 on
//! x86-64) and chosen at run time for the CPU (no `-C target-cpu` needed). Every other model, method or controller
//! takes the generic scalar path ([`rollout_generic`], [`rollout_closed_loop_generic`]);
//! the choice is made from the types alone, so callers (and the Python binding) get
//! the fast path without asking.
//!
//! - Accuracy: the kernels agree with the generic path to 1e-12 (max abs difference,
//!   tested on workloads W1–W3; measured about 5e-15). They round differently only
//!   because they compute `sin`/`cos` by polynomials (≤ 2 ulp) and by the
//!   angle-addition identities: within one RK4 step the stage headings are small
//!   rotations of the step's heading, and a step's heading `sin, cos` are carried to
//!   the next, recomputed from the stored heading every 32 steps to bound drift.
//! - They use no fused multiply-add, so all instruction sets give the same bits.
//!   [`simd_level`] names the one in use; the environment variable
//!   `DIFFDRIVE_SIMD=avx2` or `=portable` lowers it (read once per process).
//! - Memory: each thread keeps one tile of 32 steps of controls and states on its
//!   stack (about 14 KiB); the measured peak of a W1 trajectory rollout
//!   (4096 × 1001 × 3, through Python) is the 96 096 KiB output plus 4 KiB, of W2's
//!   the 160 160 KiB output plus 4 KiB.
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

use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use crate::error::{Error, Result, check};
use crate::integrate::{Dynamics, FixedStep, Input, Rk4, State, check_stable_step};

mod buffer;
mod fast;
mod simd;

pub use buffer::OutputBuffer;

/// A state-feedback law evaluated once per step inside a closed-loop rollout.
///
/// It is a pure function of the robot index (for per-robot references), the time at
/// the start of the step `t = k·dt` (s) and the state at that time; the returned input
/// is held over the step (zero-order hold). Being pure, it gives the same results
/// whatever the thread count.
pub trait Controller<const NX: usize, const NU: usize>: Send + Sync {
    /// The input to hold over the step that starts at time `t` for robot `robot`.
    fn control(&self, robot: usize, t: f64, state: &State<NX>) -> Input<NU>;
}

/// Robots per rayon task. Fixed (not derived from the thread count) and a multiple of
/// every SIMD lane count, so no robot's arithmetic depends on the pool.
pub const ROBOTS_PER_TASK: usize = 32;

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
    cancel: Option<&'a AtomicBool>,
}

impl<'a> Batch<'a> {
    /// A batch of `robots` `N ≥ 1` robots advanced by `steps` `T ≥ 0` steps of `dt`
    /// seconds (finite, > 0), writing `output`. No cancellation, no finite check.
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
            finite_check: false,
            cancel: None,
        })
    }

    /// Check after every step that each state is finite, stopping with
    /// [`Error::NonFiniteState`] at the first NaN or infinity (lowest robot index,
    /// then first step). Costs a few percent; off by default.
    pub fn with_finite_check(mut self, enabled: bool) -> Self {
        self.finite_check = enabled;
        self
    }

    /// Stop with [`Error::Interrupted`] soon after `flag` becomes `true` (it is read
    /// every [`CANCEL_CHECK_STEPS`] steps of each robot block, e.g. set by a Ctrl-C
    /// handler on another thread).
    pub fn with_cancel(mut self, flag: &'a AtomicBool) -> Self {
        self.cancel = Some(flag);
        self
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
    /// Whether the finite check is on.
    pub fn finite_check(&self) -> bool {
        self.finite_check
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

/// Initial states as a flat row-major `(rows, NX)` slice, `rows` = `N` (one state per
/// robot) or 1 (shared by every robot). Units are the model's state units.
#[derive(Debug, Clone, Copy)]
pub struct InitialStates<'a> {
    values: &'a [f64],
    rows: usize,
}

impl<'a> InitialStates<'a> {
    /// `values` of shape `(rows, NX)`, checked against the batch at the rollout call.
    pub fn new(values: &'a [f64], rows: usize) -> Self {
        Self { values, rows }
    }
    /// The flat values.
    pub fn values(&self) -> &'a [f64] {
        self.values
    }
    /// Leading dimension, `N` or 1.
    pub fn rows(&self) -> usize {
        self.rows
    }
}

/// Open-loop controls as a flat row-major `(rows, steps, NU)` slice: `rows` = `N` or 1
/// (broadcast over robots), `steps` = `T` or 1 (held for every step). Units are the
/// model's input units; input `(n, k)` is held over `[k·dt, (k+1)·dt)`.
#[derive(Debug, Clone, Copy)]
pub struct Controls<'a> {
    values: &'a [f64],
    rows: usize,
    steps: usize,
}

impl<'a> Controls<'a> {
    /// `values` of shape `(rows, steps, NU)`, checked against the batch at the
    /// rollout call.
    pub fn new(values: &'a [f64], rows: usize, steps: usize) -> Self {
        Self {
            values,
            rows,
            steps,
        }
    }
    /// The flat values.
    pub fn values(&self) -> &'a [f64] {
        self.values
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
    pub finite_check: bool,
    pub cancel: Option<&'a AtomicBool>,
    pub initial: &'a [f64],
    pub initial_shared: bool,
    pub controls: &'a [f64],
    pub controls_shared_robots: bool,
    pub controls_shared_steps: bool,
    /// Values per control row (`T` or 1 steps times `NU`).
    pub control_row: usize,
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
    #[inline]
    pub fn cancelled(&self) -> bool {
        self.cancel.is_some_and(|f| f.load(Ordering::Relaxed))
    }
    /// Initial state of robot `n` (first `nx` values from the returned slice).
    #[inline]
    pub fn initial_of(&self, n: usize, nx: usize) -> &[f64] {
        let row = if self.initial_shared { 0 } else { n };
        &self.initial[row * nx..(row + 1) * nx]
    }
    /// Offset of control `(n, k)` in the controls slice.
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
        None => (&[][..], true, true, 0),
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
        finite_check: batch.finite_check,
        cancel: batch.cancel,
        initial: initial.values,
        initial_shared: initial.rows == 1,
        controls: controls_values,
        controls_shared_robots: shared_robots,
        controls_shared_steps: shared_steps,
        control_row,
    })
}

/// [`validate`] plus: every model must be stable at the batch's step under `method`.
fn prepare<'a, M, S, const NX: usize, const NU: usize>(
    method: S,
    models: &[M],
    batch: &Batch<'a>,
    initial: InitialStates<'a>,
    controls: Option<Controls<'a>>,
    output: usize,
) -> Result<Plan<'a>>
where
    M: Dynamics<NX, NU>,
    S: FixedStep<M, NX, NU>,
{
    let plan = validate(batch, NX, NU, models.len(), initial, controls, output)?;
    models
        .iter()
        .try_for_each(|m| check_stable_step(method, m, plan.dt))?;
    if let Some(c) = controls {
        check_control_rows(models, c, batch.robots)?;
    }
    Ok(plan)
}

/// Every open-loop control row must be admissible for the model(s) that will read it
/// ([`Dynamics::check_input`]); the error names the row as `controls[robot, step]`.
/// For models that accept every input the loop has no effect and compiles away.
fn check_control_rows<M, const NX: usize, const NU: usize>(
    models: &[M],
    controls: Controls<'_>,
    robots: usize,
) -> Result<()>
where
    M: Dynamics<NX, NU>,
{
    if controls.steps == 0 {
        return Ok(());
    }
    for (row, values) in controls.values.chunks_exact(NU).enumerate() {
        let (robot, step) = (row / controls.steps, row % controls.steps);
        let input = Input::<NU>::from_column_slice(values);
        // Shared models read every row; per-robot models read their own robot's rows,
        // or every robot's model reads a shared row.
        let readers = if models.len() == 1 {
            0..1
        } else if controls.rows == robots {
            robot..robot + 1
        } else {
            0..models.len()
        };
        for m in &models[readers] {
            m.check_input(&input).map_err(|e| Error::Invalid {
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
                rule: format!("row [{robot}, {step}] is not admissible: {e}"),
            })?;
        }
    }
    Ok(())
}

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
/// size than a process killed half-way through the rollout.
///
/// # Errors
/// [`Error::TooLarge`] naming `output`, with the bytes needed and the bytes available.
pub fn check_output_fits(values: usize) -> Result<()> {
    let bytes = values as u128 * 8;
    match available_memory_bytes() {
        Some(available) if bytes > u128::from(available) => Err(Error::TooLarge {
            name: "output",
            bytes,
            limit: u128::from(available),
        }),
        _ => Ok(()),
    }
}

/// Run `task(first_robot, output_chunk)` over fixed chunks of [`ROBOTS_PER_TASK`]
/// robots in parallel and return the error of the lowest-numbered chunk, if any
/// (an interruption wins over other errors, so Ctrl-C always reads as such).
pub(crate) fn for_each_chunk<F>(
    plan: &Plan<'_>,
    nx: usize,
    output: &mut [f64],
    task: F,
) -> Result<()>
where
    F: Fn(usize, &mut [f64]) -> Result<()> + Sync,
{
    let stride = plan.out_stride(nx);
    if stride == 0 {
        return Ok(());
    }
    let first = output
        .par_chunks_mut(ROBOTS_PER_TASK * stride)
        .enumerate()
        .map(|(i, chunk)| match task(i * ROBOTS_PER_TASK, chunk) {
            Ok(()) => None,
            Err(e) => Some((i, e)),
        })
        .reduce(
            || None,
            |a, b| match (a, b) {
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
            },
        );
    first.map_or(Ok(()), |(_, e)| Err(e))
}

/// Where a generic rollout takes the input of robot `n` at step `k`.
trait InputSource<const NX: usize, const NU: usize>: Sync {
    fn input(&self, plan: &Plan<'_>, robot: usize, step: usize, state: &State<NX>) -> Input<NU>;
}

struct OpenLoop;

impl<const NX: usize, const NU: usize> InputSource<NX, NU> for OpenLoop {
    #[inline]
    fn input(&self, plan: &Plan<'_>, robot: usize, step: usize, _: &State<NX>) -> Input<NU> {
        let at = plan.control_offset(robot, step, NU);
        Input::<NU>::from_column_slice(&plan.controls[at..at + NU])
    }
}

struct ClosedLoop<'c, C>(&'c C);

impl<C, const NX: usize, const NU: usize> InputSource<NX, NU> for ClosedLoop<'_, C>
where
    C: Controller<NX, NU>,
{
    #[inline]
    fn input(&self, plan: &Plan<'_>, robot: usize, step: usize, state: &State<NX>) -> Input<NU> {
        self.0.control(robot, step as f64 * plan.dt, state)
    }
}

/// The generic scalar path: one robot at a time, `method.step` per step.
fn generic<M, S, I, const NX: usize, const NU: usize>(
    method: S,
    models: &[M],
    source: &I,
    plan: &Plan<'_>,
    output: &mut [f64],
) -> Result<()>
where
    M: Dynamics<NX, NU>,
    S: FixedStep<M, NX, NU>,
    I: InputSource<NX, NU>,
{
    let stride = plan.out_stride(NX);
    for_each_chunk(plan, NX, output, |first, chunk| {
        for (i, out) in chunk.chunks_exact_mut(stride).enumerate() {
            let n = first + i;
            let model = &models[if models.len() == 1 { 0 } else { n }];
            let mut x = State::<NX>::from_column_slice(plan.initial_of(n, NX));
            if plan.trajectory {
                out[..NX].copy_from_slice(x.as_slice());
            }
            for k in 0..plan.steps {
                if k.is_multiple_of(CANCEL_CHECK_STEPS) && k > 0 && plan.cancelled() {
                    return Err(Error::Interrupted);
                }
                let u = source.input(plan, n, k, &x);
                x = method.step(model, &x, &u, plan.dt);
                if plan.finite_check && !x.iter().all(|v| v.is_finite()) {
                    return Err(Error::NonFiniteState { robot: n, step: k });
                }
                if plan.trajectory {
                    out[(k + 1) * NX..(k + 2) * NX].copy_from_slice(x.as_slice());
                }
            }
            if !plan.trajectory {
                out.copy_from_slice(x.as_slice());
            }
        }
        Ok(())
    })
}

/// Open-loop rollout of `N` robots with `method`, routed to a SIMD kernel when one
/// exists for `(M, S)` (see the [module docs](self#fast-kernels)) and to
/// [`rollout_generic`] otherwise.
///
/// - `models`: `[M; N]` (one per robot, e.g. Monte Carlo over constants) or `[M; 1]`.
/// - `initial`: `(N | 1, NX)` states; `controls`: `(N | 1, T | 1, NU)` inputs.
/// - `output`: `(N, T + 1, NX)` or `(N, NX)` per [`Batch::output`], overwritten.
///
/// The `'static` bounds let the router recognise the model type; a model that
/// borrows data can use [`rollout_generic`].
///
/// # Errors
/// [`Error::Shape`] for a buffer of the wrong size (naming it, expected vs given),
/// [`Error::StepTooLarge`] for a model that is unstable at `dt`, [`Error::TooLarge`], [`Error::Interrupted`], [`Error::NonFiniteState`] as in the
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
    M: Dynamics<NX, NU> + 'static,
    S: FixedStep<M, NX, NU> + 'static,
{
    let plan = prepare(method, models, batch, initial, Some(controls), output.len())?;
    if is::<S, Rk4>()
        && let Some(done) = fast::open_loop(models, &plan, output)
    {
        return done;
    }
    generic(method, models, &OpenLoop, &plan, output)
}

/// Open-loop rollout on the generic scalar path, for any model (no `'static` bound);
/// arguments, layout and errors as [`rollout`]. The reference the fast kernels are
/// tested against.
///
/// # Errors
/// As [`rollout`].
pub fn rollout_generic<M, S, const NX: usize, const NU: usize>(
    method: S,
    models: &[M],
    initial: InitialStates<'_>,
    controls: Controls<'_>,
    batch: &Batch<'_>,
    output: &mut [f64],
) -> Result<()>
where
    M: Dynamics<NX, NU>,
    S: FixedStep<M, NX, NU>,
{
    let plan = prepare(method, models, batch, initial, Some(controls), output.len())?;
    generic(method, models, &OpenLoop, &plan, output)
}

/// Closed-loop rollout: at the start of step `k` (time `t = k·dt`, s) robot `n`'s
/// input is `controller.control(n, t, x_k)`, held over the step. Routed to a SIMD
/// kernel for `Unicycle` + [`Rk4`] under `HandTracker<CircleReference>` (workload
/// W3), to [`rollout_closed_loop_generic`] otherwise.
///
/// `models` `[M; N | 1]`, `initial` `(N | 1, NX)`, `output` as in [`rollout`].
///
/// # Errors
/// As [`rollout`].
pub fn rollout_closed_loop<M, S, C, const NX: usize, const NU: usize>(
    method: S,
    models: &[M],
    controller: &C,
    initial: InitialStates<'_>,
    batch: &Batch<'_>,
    output: &mut [f64],
) -> Result<()>
where
    M: Dynamics<NX, NU> + 'static,
    S: FixedStep<M, NX, NU> + 'static,
    C: Controller<NX, NU> + 'static,
{
    let plan = prepare(method, models, batch, initial, None, output.len())?;
    if is::<S, Rk4>()
        && let Some(done) = fast::closed_loop(models, controller, &plan, output)
    {
        return done;
    }
    generic(method, models, &ClosedLoop(controller), &plan, output)
}

/// Closed-loop rollout on the generic scalar path, for any model and controller;
/// arguments, layout and errors as [`rollout_closed_loop`].
///
/// # Errors
/// As [`rollout`].
pub fn rollout_closed_loop_generic<M, S, C, const NX: usize, const NU: usize>(
    method: S,
    models: &[M],
    controller: &C,
    initial: InitialStates<'_>,
    batch: &Batch<'_>,
    output: &mut [f64],
) -> Result<()>
where
    M: Dynamics<NX, NU>,
    S: FixedStep<M, NX, NU>,
    C: Controller<NX, NU>,
{
    let plan = prepare(method, models, batch, initial, None, output.len())?;
    generic(method, models, &ClosedLoop(controller), &plan, output)
}

/// The SIMD instruction set the fast kernels use on this CPU: `"avx512f"`, `"avx2"`
/// or `"portable"` (detected once at run time; no build flags needed).
pub fn simd_level() -> &'static str {
    simd::Level::detect().name()
}

#[inline]
fn is<A: 'static, B: 'static>() -> bool {
    std::any::TypeId::of::<A>() == std::any::TypeId::of::<B>()
}
