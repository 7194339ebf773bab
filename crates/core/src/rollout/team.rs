//! A team of the thread pool's workers that stays awake between the segments of a
//! closed loop through a [`Policy`](crate::policy::Policy).
//!
//! A policy rollout alternates the policy (on the calling thread; for a Python
//! controller, hundreds of microseconds of NumPy) with a short segment of steps of
//! every robot (tens of microseconds for thousands of robots). Handing each segment
//! to rayon costs more than it saves: by the time the policy returns, the pool's
//! workers have gone to sleep, and waking them (then being woken when they finish)
//! took ~100 µs per segment on a 2-core VM, against ~35 µs of arithmetic saved.
//!
//! So the caller runs its segments with a team: helper jobs spawned once into the
//! pool's scope, which after each segment wait for the next one by spinning
//! (yielding the core to any other runnable thread) for up to [`SPIN`], the
//! policy of OpenMP runtimes (`GOMP_SPINCOUNT`, `KMP_BLOCKTIME`) for the same
//! problem. Rayon has no such knob: its idle workers sleep after a few dozen
//! yields. A helper that waited longer leaves the team and its worker returns to
//! the pool; the next segment spawns a new one, at rayon's wake-up cost, and does
//! not wait for it.
//!
//! Work is handed out by claiming chunk indices from one atomic word that also
//! holds the segment's number, so the caller never depends on a helper: it claims
//! chunks itself until none is left, then waits only for chunks that helpers have
//! claimed and are running. A pool too busy to start a helper (or a pool of one
//! thread) makes the segment serial, never stuck.

use std::any::Any;
use std::panic::{AssertUnwindSafe, catch_unwind, resume_unwind};
use std::ptr::NonNull;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// How long a helper waits, awake, for the next segment before it leaves the team.
/// Longer than a typical NumPy controller's call for thousands of robots
/// (0.1–1 ms); a policy slower than this pays one wake-up per call instead.
pub(crate) const SPIN: Duration = Duration::from_millis(2);

/// Spin-loop hints between two yields of a waiting thread.
const SPINS_PER_YIELD: u32 = 64;

/// The work of one segment: called once for each chunk index `0..chunks`, from any
/// of the team's threads, each index exactly once. It records its own errors.
type Job<'a> = dyn Fn(usize) + Sync + 'a;

/// The segment being handed out.
struct Published {
    /// Segment number, as in [`Team::claim`]'s high half.
    segment: u32,
    chunks: u32,
    /// Valid while chunks of `segment` are unclaimed or running: [`Team::run`]
    /// returns only once every chunk has finished.
    job: Option<NonNull<Job<'static>>>,
}

// SAFETY: `job` points to a `Sync` closure that outlives every use of it (see
// `Published::job`); the rest is plain data.
unsafe impl Send for Published {}

/// The team of one policy rollout.
pub(crate) struct Team {
    /// `segment << 32 | next unclaimed chunk`.
    claim: AtomicU64,
    /// Chunks of the current segment that have finished.
    finished: AtomicUsize,
    published: Mutex<Published>,
    /// Helpers spawned and not yet gone.
    active: AtomicUsize,
    /// How many helpers to keep.
    wanted: usize,
    stop: AtomicBool,
    /// The first panic of a chunk run by a helper, resumed by the caller.
    panic: Mutex<Option<Box<dyn Any + Send>>>,
}

fn pack(segment: u32, next: u32) -> u64 {
    (u64::from(segment) << 32) | u64::from(next)
}

fn unpack(word: u64) -> (u32, u32) {
    ((word >> 32) as u32, word as u32)
}

impl Team {
    /// A team of the caller and `helpers` helper jobs.
    pub(crate) fn new(helpers: usize) -> Self {
        Self {
            claim: AtomicU64::new(pack(0, 0)),
            finished: AtomicUsize::new(0),
            published: Mutex::new(Published {
                segment: 0,
                chunks: 0,
                job: None,
            }),
            active: AtomicUsize::new(0),
            wanted: helpers,
            stop: AtomicBool::new(false),
            panic: Mutex::new(None),
        }
    }

    /// Run `job` for every chunk index `0..chunks` on the caller and whichever
    /// helpers are awake, spawning helpers into `scope` up to the team's size.
    /// Returns when every chunk has finished; a panic inside a chunk is resumed
    /// here, after that.
    pub(crate) fn run<'s>(&'s self, scope: &rayon::Scope<'s>, chunks: usize, job: &Job<'_>) {
        let chunks = u32::try_from(chunks).expect("fewer than 2^32 chunks per segment");
        // SAFETY: only the lifetime is erased. Helpers call the job only for a chunk
        // they claimed in this segment, and this function returns (ending the
        // borrow) only after every chunk of it has finished; a helper that claims
        // nothing never calls it.
        let job_ptr = NonNull::from(unsafe { std::mem::transmute::<&Job<'_>, &Job<'static>>(job) });
        let segment = {
            let mut published = lock(&self.published);
            published.segment = published.segment.wrapping_add(1);
            published.chunks = chunks;
            published.job = Some(job_ptr);
            self.finished.store(0, Ordering::Relaxed);
            // Release: a helper that sees the new segment sees the job and the data
            // the caller wrote before.
            self.claim
                .store(pack(published.segment, 0), Ordering::Release);
            published.segment
        };
        while self.active.load(Ordering::Relaxed) < self.wanted {
            self.active.fetch_add(1, Ordering::Relaxed);
            scope.spawn(move |_| self.help(segment.wrapping_sub(1)));
        }
        self.work(segment, chunks, job);
        let mut spins = 0;
        // Acquire: every chunk's writes are visible once it counts as finished.
        while self.finished.load(Ordering::Acquire) < chunks as usize {
            pause(&mut spins);
        }
        if let Some(payload) = lock(&self.panic).take() {
            resume_unwind(payload);
        }
    }

    /// Claim and run chunks of `segment` until none is left.
    fn work(&self, segment: u32, chunks: u32, job: &Job<'_>) {
        let mut word = self.claim.load(Ordering::Acquire);
        loop {
            let (s, next) = unpack(word);
            if s != segment || next >= chunks {
                return;
            }
            match self.claim.compare_exchange_weak(
                word,
                pack(segment, next + 1),
                Ordering::Acquire,
                Ordering::Acquire,
            ) {
                Ok(_) => {
                    if let Err(payload) = catch_unwind(AssertUnwindSafe(|| job(next as usize))) {
                        lock(&self.panic).get_or_insert(payload);
                    }
                    self.finished.fetch_add(1, Ordering::Release);
                    word = self.claim.load(Ordering::Acquire);
                }
                Err(current) => word = current,
            }
        }
    }

    /// A helper's life: serve each new segment after `seen`, leave when the team
    /// stops or no segment came for [`SPIN`].
    fn help(&self, mut seen: u32) {
        let mut idle_since = Instant::now();
        let mut spins = 0;
        loop {
            if self.stop.load(Ordering::Acquire) {
                break;
            }
            let (segment, _) = unpack(self.claim.load(Ordering::Acquire));
            if segment != seen {
                let current = {
                    let published = lock(&self.published);
                    (published.segment == segment)
                        .then_some(published.chunks)
                        .zip(published.job)
                };
                if let Some((chunks, job)) = current {
                    // SAFETY: see `Published::job`; `work` calls it only for a chunk
                    // claimed in `segment`, which the caller waits for.
                    self.work(segment, chunks, unsafe { job.as_ref() });
                }
                seen = segment;
                idle_since = Instant::now();
                spins = 0;
                continue;
            }
            if idle_since.elapsed() > SPIN {
                self.active.fetch_sub(1, Ordering::Relaxed);
                // A segment published meanwhile may have counted on this helper.
                let (segment, _) = unpack(self.claim.load(Ordering::Acquire));
                if segment == seen || self.stop.load(Ordering::Acquire) {
                    return;
                }
                self.active.fetch_add(1, Ordering::Relaxed);
                idle_since = Instant::now();
                continue;
            }
            pause(&mut spins);
        }
        self.active.fetch_sub(1, Ordering::Relaxed);
    }

    /// Tell the helpers to leave (the rollout is over).
    pub(crate) fn stop(&self) {
        self.stop.store(true, Ordering::Release);
    }
}

/// One step of a wait: a spin-loop hint, and every [`SPINS_PER_YIELD`] a yield of
/// the core to any other runnable thread.
fn pause(spins: &mut u32) {
    *spins += 1;
    if (*spins).is_multiple_of(SPINS_PER_YIELD) {
        std::thread::yield_now();
    } else {
        std::hint::spin_loop();
    }
}

/// A mutex's contents; a poisoned one (a panic while it was held, which the team
/// resumes anyway) is still read.
fn lock<T>(mutex: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    mutex
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every chunk runs exactly once per segment, on whichever threads, and the
    /// caller returns only after all of them.
    #[test]
    fn every_chunk_once_per_segment() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(3)
            .build()
            .unwrap();
        let counts: Vec<AtomicUsize> = (0..37).map(|_| AtomicUsize::new(0)).collect();
        pool.install(|| {
            let team = Team::new(2);
            rayon::in_place_scope(|scope| {
                for segment in 1..=if cfg!(miri) { 3 } else { 200 } {
                    team.run(scope, counts.len(), &|i| {
                        counts[i].fetch_add(1, Ordering::Relaxed);
                    });
                    assert!(counts.iter().all(|c| c.load(Ordering::Relaxed) == segment));
                }
                team.stop();
            });
        });
    }

    /// A panic inside a chunk reaches the caller after the segment.
    #[test]
    fn a_chunk_panic_is_resumed() {
        let team = Team::new(1);
        let caught = catch_unwind(AssertUnwindSafe(|| {
            rayon::in_place_scope(|scope| {
                team.run(scope, 4, &|i| assert!(i != 2, "chunk {i}"));
                team.stop();
            })
        }));
        team.stop();
        assert!(caught.is_err());
    }
}
