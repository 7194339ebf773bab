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
//! Work is handed out by claiming chunk indices from atomic words that also hold
//! the segment's number, so the caller never depends on a helper: it claims chunks
//! itself until none is left, then waits only for chunks that helpers have claimed
//! and are running. Each thread of the team has a home range of the chunks, one
//! word per range, and claims from its own range first, then from the others': a
//! chunk's robots (their resident lanes, states and inputs) then stay in the cache
//! of the core that advanced them last time, instead of moving between cores at
//! every segment, which on a 2-core VM made a segment of 4096 unicycles as slow on
//! two threads as on one. A pool too busy to start a helper (or a pool of one
//! thread) makes the segment serial, never stuck.
//!
//! While they wait, helpers hold the pool's workers: a policy that runs parallel
//! rayon work of its own on the same pool (a nested rollout, say) gets the other
//! workers only, and when the caller is itself a worker, waiting on that work may
//! pick up a queued helper and spin in it for up to [`SPIN`] first. A batch on a
//! pool of one thread (`threads=1`) has no team.

use std::any::Any;
use std::panic::{AssertUnwindSafe, catch_unwind, resume_unwind};
use std::ptr::NonNull;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering, fence};
use std::time::{Duration, Instant};

/// How long a helper waits, awake, for the next segment before it leaves the team.
/// Longer than a typical NumPy controller's call for thousands of robots
/// (0.1–1 ms); a policy slower than this pays one wake-up per call instead.
pub(crate) const SPIN: Duration = Duration::from_millis(2);

/// [`SPIN`] for the helpers of the [`shared`] team: long enough to catch the
/// next rollout of a loop that does some NumPy in between, short enough that
/// other rayon work on the global pool is not kept waiting long for its workers.
pub(crate) const SHARED_SPIN: Duration = Duration::from_micros(500);

/// Spin-loop hints between two yields of a waiting thread.
const SPINS_PER_YIELD: u32 = 64;

/// The work of one segment: called once for each chunk index `0..chunks`, from any
/// of the team's threads, each index exactly once. It records its own errors.
type Job<'a> = dyn Fn(usize) + Sync + 'a;

/// Most chunks of one segment: the claim word's low bits.
pub(crate) const MAX_CHUNKS: usize = (1 << CHUNK_BITS) - 1;
const CHUNK_BITS: u32 = 16;
/// Segment numbers wrap after 2^48 segments (years at a microsecond each), so a
/// claim word is never reused while a helper may still hold an older one.
const SEGMENT_MASK: u64 = (1 << (64 - CHUNK_BITS)) - 1;

/// The segment being handed out.
struct Published {
    /// Segment number, as in [`Team::claim`]'s high bits.
    segment: u64,
    chunks: usize,
    /// The segment's job, dereferenced only by a thread that claimed one of its
    /// chunks: [`Team::run`] returns (ending the job's borrow) only once every chunk
    /// has finished, and clears it.
    job: Option<NonNull<Job<'static>>>,
}

// SAFETY: `job` points to a `Sync` closure, called only while it lives (see
// `Published::job`); the rest is plain data.
unsafe impl Send for Published {}

/// The team of one policy rollout.
pub(crate) struct Team {
    /// `segment << CHUNK_BITS`: the segment being handed out.
    claim: AtomicU64,
    /// One word per home range ([`home_range`]), the caller's first:
    /// `segment << CHUNK_BITS | next unclaimed chunk of the range`.
    homes: Box<[AtomicU64]>,
    /// Chunks of the current segment that have finished.
    finished: AtomicUsize,
    published: Mutex<Published>,
    /// A segment is being run (`run` is not reentrant).
    running: AtomicBool,
    /// Helpers spawned and not yet gone.
    active: AtomicUsize,
    /// How many helpers to keep.
    wanted: usize,
    stop: AtomicBool,
    /// How long a helper waits, awake, for the next segment.
    spin: Duration,
    /// The first panic of a chunk run by a helper, resumed by the caller.
    panic: Mutex<Option<Box<dyn Any + Send>>>,
}

fn pack(segment: u64, next: usize) -> u64 {
    (segment << CHUNK_BITS) | next as u64
}

fn unpack(word: u64) -> (u64, usize) {
    (word >> CHUNK_BITS, (word & MAX_CHUNKS as u64) as usize)
}

/// Home range `r` of `ranges` (one per thread of the team) of chunks `0..chunks`,
/// as `(start, end)`: the ranges cover every chunk once, in order.
fn home_range(r: usize, ranges: usize, chunks: usize) -> (usize, usize) {
    (r * chunks / ranges, (r + 1) * chunks / ranges)
}

/// Counts a claimed chunk as finished when dropped, even while unwinding.
struct Finish<'a>(&'a AtomicUsize);

impl Drop for Finish<'_> {
    fn drop(&mut self) {
        // Release: the chunk's writes are visible to the caller that sees it.
        self.0.fetch_add(1, Ordering::Release);
    }
}

impl Team {
    /// A team of the caller and `helpers` helper jobs, which wait [`SPIN`].
    pub(crate) fn new(helpers: usize) -> Self {
        Self::with_spin(helpers, SPIN)
    }

    /// A team of the caller and `helpers` helper jobs, which wait `spin` for the
    /// next segment before they leave.
    pub(crate) fn with_spin(helpers: usize, spin: Duration) -> Self {
        Self {
            spin,
            claim: AtomicU64::new(pack(0, 0)),
            homes: (0..=helpers).map(|_| AtomicU64::new(pack(0, 0))).collect(),
            finished: AtomicUsize::new(0),
            published: Mutex::new(Published {
                segment: 0,
                chunks: 0,
                job: None,
            }),
            running: AtomicBool::new(false),
            active: AtomicUsize::new(0),
            wanted: helpers,
            stop: AtomicBool::new(false),
            panic: Mutex::new(None),
        }
    }

    /// Run `job` for every chunk index `0..chunks` (at most [`MAX_CHUNKS`]) on the
    /// caller and whichever helpers are awake, spawning helpers into `scope` up to
    /// the team's size. Returns when every chunk has finished; a panic inside a
    /// chunk is resumed here, after that.
    ///
    /// # Panics
    /// For more than [`MAX_CHUNKS`] chunks, or when called while another call on
    /// the same team is running (from inside a chunk, or from another thread).
    pub(crate) fn run<'s>(&'s self, scope: &rayon::Scope<'s>, chunks: usize, job: &Job<'_>) {
        assert!(
            !self.running.swap(true, Ordering::Acquire),
            "Team::run is not reentrant"
        );
        self.segment(chunks, job, &|home, seen| {
            scope.spawn(move |_| self.help(home, seen));
        });
    }

    /// [`run`](Self::run) on the pool-wide team ([`shared`]) if no other thread
    /// is running a segment on it, helpers spawned into rayon's global pool;
    /// `false` (nothing run) if one is.
    ///
    /// # Panics
    /// For more than [`MAX_CHUNKS`] chunks.
    pub(crate) fn try_run_shared(&'static self, chunks: usize, job: &Job<'_>) -> bool {
        if self.running.swap(true, Ordering::Acquire) {
            return false;
        }
        self.segment(chunks, job, &|home, seen| {
            rayon::spawn(move || self.help(home, seen));
        });
        true
    }

    /// The body of [`run`](Self::run), `running` already set: publish the segment,
    /// spawn the missing helpers by `spawn(home, last segment seen)`, work, wait.
    fn segment(&self, chunks: usize, job: &Job<'_>, spawn: &dyn Fn(usize, u64)) {
        if chunks > MAX_CHUNKS {
            self.running.store(false, Ordering::Release);
            panic!("at most {MAX_CHUNKS} chunks per segment");
        }
        // SAFETY: only the lifetime is erased. The pointer is dereferenced only by a
        // thread that claimed a chunk of this segment, before that chunk counts as
        // finished; this function waits for every chunk and clears the pointer
        // before it returns and the borrow ends.
        let job_ptr = NonNull::from(unsafe { std::mem::transmute::<&Job<'_>, &Job<'static>>(job) });
        let segment = {
            let mut published = lock(&self.published);
            published.segment = (published.segment + 1) & SEGMENT_MASK;
            published.chunks = chunks;
            published.job = Some(job_ptr);
            self.finished.store(0, Ordering::Relaxed);
            let ranges = self.homes.len();
            for (r, home) in self.homes.iter().enumerate() {
                let (start, _) = home_range(r, ranges, chunks);
                home.store(pack(published.segment, start), Ordering::Relaxed);
            }
            // Release: a helper that sees the new segment sees the job, the home
            // words and the data the caller wrote before.
            self.claim
                .store(pack(published.segment, 0), Ordering::Release);
            published.segment
        };
        // Pairs with the fence of a helper leaving the team: either it sees this
        // segment and stays, or this sees it gone and spawns another.
        fence(Ordering::SeqCst);
        while self.active.load(Ordering::Relaxed) < self.wanted {
            // Helpers that left and came back may share a home: only affinity.
            let home = 1 + self.active.fetch_add(1, Ordering::Relaxed) % self.wanted;
            spawn(home, segment.wrapping_sub(1) & SEGMENT_MASK);
        }
        self.work(0, segment, chunks, job_ptr);
        let mut spins = 0;
        // Acquire: every chunk's writes are visible once it counts as finished.
        while self.finished.load(Ordering::Acquire) < chunks {
            pause(&mut spins);
        }
        lock(&self.published).job = None;
        self.running.store(false, Ordering::Release);
        if let Some(payload) = lock(&self.panic).take() {
            resume_unwind(payload);
        }
    }

    /// Claim and run chunks of `segment` until none is left: those of home range
    /// `home` first, then those of the next ranges in turn.
    fn work(&self, home: usize, segment: u64, chunks: usize, job: NonNull<Job<'static>>) {
        let ranges = self.homes.len();
        for r in (0..ranges).map(|i| (home + i) % ranges) {
            let (_, end) = home_range(r, ranges, chunks);
            self.work_range(&self.homes[r], end, segment, job);
        }
    }

    /// Claim and run chunks of `segment` from the home word `claim` until it
    /// reaches `end` (or a newer segment).
    fn work_range(&self, claim: &AtomicU64, end: usize, segment: u64, job: NonNull<Job<'static>>) {
        let mut word = claim.load(Ordering::Acquire);
        loop {
            let (s, next) = unpack(word);
            if s != segment || next >= end {
                return;
            }
            match claim.compare_exchange_weak(
                word,
                pack(segment, next + 1),
                Ordering::Acquire,
                Ordering::Acquire,
            ) {
                Ok(_) => {
                    let _finish = Finish(&self.finished);
                    // SAFETY: chunk `next` of `segment` is claimed and not yet
                    // finished, so the caller is still waiting in `run` and the job
                    // lives (see `Published::job`).
                    let job = unsafe { job.as_ref() };
                    if let Err(payload) = catch_unwind(AssertUnwindSafe(|| job(next))) {
                        let mut first = lock(&self.panic);
                        if first.is_none() {
                            *first = Some(payload);
                        } else {
                            // Dropping it could panic again, outside any catch.
                            std::mem::forget(payload);
                        }
                    }
                    drop(_finish);
                    word = claim.load(Ordering::Acquire);
                }
                Err(current) => word = current,
            }
        }
    }

    /// A helper's life: serve each new segment after `seen` from home range `home`
    /// on, leave when the team stops or no segment came for its spin time ([`SPIN`]
    /// or [`SHARED_SPIN`]).
    fn help(&self, home: usize, mut seen: u64) {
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
                    self.work(home, segment, chunks, job);
                }
                seen = segment;
                idle_since = Instant::now();
                spins = 0;
                continue;
            }
            if idle_since.elapsed() > self.spin {
                self.active.fetch_sub(1, Ordering::Relaxed);
                // Pairs with the fence in `run`: a segment published meanwhile
                // either is seen here or sees this helper gone.
                fence(Ordering::SeqCst);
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

/// The team of rayon's global pool for ordinary rollouts started outside any
/// pool ([`for_each_chunk`](super::for_each_chunk)): the caller and one helper per
/// other worker of the global pool, kept for the life of the process; `None`
/// when that pool has one thread.
///
/// A rollout handed to the pool waited for a worker to wake up before any of its
/// robots moved, and then for the caller to be woken: 15–60 µs on a 2-core VM,
/// against 20–100 µs of work in a rollout of a few thousand robots over 20 steps.
/// With the team the caller starts on the chunks at once and a helper joins when
/// it is up, or at once when it is still awake from the last rollout (it waits
/// [`SHARED_SPIN`] for the next one, as between a policy's segments).
pub(crate) fn shared() -> Option<&'static Team> {
    static TEAM: std::sync::OnceLock<Option<Team>> = std::sync::OnceLock::new();
    debug_assert!(
        rayon::current_thread_index().is_none(),
        "the shared team is for callers outside every pool"
    );
    TEAM.get_or_init(|| {
        // Outside every pool, rayon's count is the global pool's.
        let threads = rayon::current_num_threads();
        (threads > 1).then(|| Team::with_spin(threads - 1, SHARED_SPIN))
    })
    .as_ref()
}

/// A mutable slice handed out in disjoint pieces to a [`Team`]'s threads; it
/// borrows the slice for as long as it lives.
pub(crate) struct SharedMut<'a, T> {
    ptr: *mut T,
    len: usize,
    slice: std::marker::PhantomData<&'a mut [T]>,
}

// SAFETY: the pieces handed out are disjoint (see `slice`), so sharing the pointer
// lets each thread own its piece, which needs `T: Send`.
unsafe impl<T: Send> Sync for SharedMut<'_, T> {}

impl<'a, T> SharedMut<'a, T> {
    pub(crate) fn new(slice: &'a mut [T]) -> Self {
        Self {
            ptr: slice.as_mut_ptr(),
            len: slice.len(),
            slice: std::marker::PhantomData,
        }
    }

    /// Elements `start .. start + len`.
    ///
    /// # Safety
    /// No two live results may overlap. (None outlives the borrow given to
    /// [`SharedMut::new`]: [`Team::run`] and [`Team::try_run_shared`] return only
    /// after every chunk, so every piece, is done.)
    #[allow(clippy::mut_from_ref)]
    pub(crate) unsafe fn slice(&self, start: usize, len: usize) -> &mut [T] {
        assert!(
            start <= self.len && len <= self.len - start,
            "piece in bounds"
        );
        // SAFETY: in bounds (checked), not overlapping (the caller's contract).
        unsafe { std::slice::from_raw_parts_mut(self.ptr.add(start), len) }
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

    /// The home ranges of a team's threads cover every chunk once, in order.
    #[test]
    fn home_ranges_cover_every_chunk_once() {
        for ranges in 1..6 {
            for chunks in 0..40 {
                let mut next = 0;
                for r in 0..ranges {
                    let (start, end) = home_range(r, ranges, chunks);
                    assert_eq!(start, next, "{ranges} ranges of {chunks} chunks");
                    assert!(end >= start && end - start <= chunks.div_ceil(ranges));
                    next = end;
                }
                assert_eq!(next, chunks, "{ranges} ranges of {chunks} chunks");
            }
        }
    }

    /// A helper that starts or looks again after a segment ended (while the
    /// caller runs its policy) never touches that segment's job, whose closure is
    /// gone: under Miri, a dangling reference would be reported here.
    #[test]
    fn a_late_helper_leaves_a_finished_segment_alone() {
        #[inline(never)]
        fn segment<'s>(team: &'s Team, scope: &rayon::Scope<'s>, count: &AtomicUsize) {
            // The job borrows a local of this frame, dead once it returns.
            let step = [1usize; 4];
            let step = &step;
            team.run(scope, 1, &|_| {
                count.fetch_add(step[0], Ordering::Relaxed);
            });
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let count = AtomicUsize::new(0);
        pool.install(|| {
            let team = Team::new(1);
            rayon::in_place_scope(|scope| {
                for _ in 0..3 {
                    segment(&team, scope, &count);
                    // The policy's turn: time for a late helper to look.
                    for _ in 0..200 {
                        std::thread::yield_now();
                    }
                }
                team.stop();
            });
        });
        assert_eq!(count.load(Ordering::Relaxed), 3);
    }

    /// A segment cannot start inside another one's chunk: its bookkeeping would
    /// count the outer chunks as its own.
    #[test]
    fn a_nested_run_is_refused() {
        let team = Team::new(0);
        let caught = catch_unwind(AssertUnwindSafe(|| {
            rayon::in_place_scope(|scope| team.run(scope, 2, &|_| team.run(scope, 1, &|_| ())))
        }));
        let message = caught.unwrap_err();
        let text = message
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| message.downcast_ref::<&str>().copied())
            .unwrap_or("");
        assert!(text.contains("not reentrant"), "{text}");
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
