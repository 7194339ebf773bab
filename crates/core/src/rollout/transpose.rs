//! Moving a tile of values between lanes and per-robot rows with register
//! transposes.
//!
//! A tile in lane form holds entry `c` of every lane in `tile[c]` (`tile[c].lane(l)`
//! is robot `l`'s value `c`), while in a rollout's output robot `l`'s values `c` are
//! consecutive (`row_l[c]`). Moving one into the other value by value takes one
//! scalar load and one scalar store per value; for the cheapest models (a one-state
//! exact step is a multiply and an add per step) those stores bound the whole
//! rollout, at two per cycle. With AVX-512, eight entries of eight lanes are one
//! 8 × 8 block: eight vector loads, 24 in-register shuffles and eight vector stores
//! move 64 values. With AVX2 a block of 8 lanes is two 4 × 4 blocks per four
//! entries (four loads, eight shuffles and four stores per 16 values).
//!
//! LLVM does not find this itself: written as index arithmetic it becomes scalar
//! moves or gathers (microcoded on AMD Zen, and slower than the scalar moves). Hence
//! the intrinsics, one function per direction and level. The portable loops (here
//! for writing, in `Values::lanes_of_rows` for reading) are the path of every other
//! level and width, and of the entries past the last whole block, and the reference
//! the tests compare with. Moves copy bits, so every level gives the same output.
//!
//! A large trajectory (at least [`STREAM_FROM_BYTES`]) is written on the AVX-512
//! level by streaming stores ([`Streamed`]): whole aligned 64-byte lines that bypass
//! the caches, so that a line is not first read from memory to be overwritten (an
//! output that large does not stay in cache anyway). Rows are not line-aligned (a
//! row of `(T + 1)·nx` values starts anywhere in a line), so each row's values are
//! shifted into line position by one permute with the previous 8 values of the
//! row, which a block carries from tile to tile; a row's first and last partial
//! lines, shared with its neighbours, are written by ordinary masked stores.
//! Measured on AMD Zen 5 (2 threads, through Python, against `DIFFDRIVE_STREAM=never`,
//! four alternated rounds): W2's trajectory 1.1–1.5× as fast, the master-slave
//! exact step's 1.2–1.4×, a one-state motor's 1.0–1.4×, W1's 0.9–1.15×. The AVX2
//! level writes with ordinary stores: streaming stores there, tried in 32-byte
//! halves of lines (a line's halves written apart, and then together), measured
//! 0.7–0.85× and then 0.9–1.2× of ordinary stores on the same machine.
//! `DIFFDRIVE_STREAM` = `always` or `never` overrides the size rule (read once per
//! process).

use super::dispatch::Level;
use crate::lanes::{MAX_LANES, Real};

/// Write `tile` to the rows of its lanes: `tile[c].lane(l)` to `rows[l · stride + c]`
/// for every entry `c` and every lane `l < live`. On the AVX-512 and AVX2 levels a
/// full block of 8 lanes moves by register transposes.
///
/// # Panics
/// If a row reaches beyond `rows` (`(live − 1) · stride + tile.len() > rows.len()`)
/// or `live > R::LANES`.
#[inline(always)]
pub(super) fn lanes_to_rows<R: Real>(
    level: Option<Level>,
    tile: &[R],
    live: usize,
    rows: &mut [f64],
    stride: usize,
) {
    assert!(live <= R::LANES, "{live} live lanes of {}", R::LANES);
    if live == 0 || tile.is_empty() {
        return;
    }
    assert!(
        (live - 1) * stride + tile.len() <= rows.len(),
        "rows of {} values at stride {stride} beyond {}",
        tile.len(),
        rows.len()
    );
    // Only the x86-64 levels below assign it.
    #[cfg_attr(not(target_arch = "x86_64"), allow(unused_mut))]
    let mut done = 0;
    #[cfg(any(avx512_kernel, target_has_avx512))]
    if R::LANES == 8 && live == 8 && level.is_some_and(Level::is_avx512) {
        // SAFETY: the CPU has AVX-512F (a `Level` is only made by detection); the
        // 8 rows of `tile.len()` values at `stride` are inside `rows` (asserted).
        done = unsafe { avx512::lanes_to_rows(tile, rows.as_mut_ptr(), stride) };
    }
    #[cfg(any(avx2_kernel, target_has_avx2))]
    if R::LANES == 8 && live == 8 && level.is_some_and(Level::is_avx2) {
        // SAFETY: as above, for AVX2.
        done = unsafe { avx2::lanes_to_rows(tile, rows.as_mut_ptr(), stride) };
    }
    let _ = level;
    // The entries past the whole blocks (all of them on other levels and widths).
    portable_lanes_to_rows(&tile[done..], live, &mut rows[done..], stride);
}

/// Outputs of at least this many bytes are written by streaming stores on the
/// AVX-512 level ([`Streamed`]); below, ordinary stores leave the output in cache
/// for the caller. Measured on AMD Zen 5 (2 threads, 2 MiB of L2 per core, 32 MiB
/// of L3; through Python, `DIFFDRIVE_STREAM=always` against ordinary stores, two
/// alternated rounds, M robot-steps/s): a one-state exact step's trajectory of
/// 1 MiB (128 robots × 1000 steps) 953–1327 against 638–952, of 8 MiB 1288–1336
/// against 788–1016, of 16 MiB 1149–1217 against 677–699; the coupled drive's of
/// 5 MiB 132–140 against 117–119. Streaming stores were as fast or faster at every
/// size from 1 MiB (an earlier threshold of 16 MiB, half the L3, left outputs of
/// 1–16 MiB at the ordinary stores' speed).
pub(super) const STREAM_FROM_BYTES: usize = 1 << 20;

/// Whether an output of `bytes` bytes is written by streaming stores: by
/// [`STREAM_FROM_BYTES`], unless the environment variable `DIFFDRIVE_STREAM` is
/// `always` or `never` (`auto`, empty or unset: the size rule; anything else is
/// reported once on standard error and treated as `auto`). Read once per process.
pub(super) fn streams(bytes: usize) -> bool {
    static RULE: std::sync::OnceLock<Option<bool>> = std::sync::OnceLock::new();
    let rule = *RULE.get_or_init(|| {
        let wanted = std::env::var("DIFFDRIVE_STREAM").ok();
        match wanted.as_deref().map(str::trim) {
            Some("always") => Some(true),
            Some("never") => Some(false),
            None | Some("" | "auto") => None,
            Some(other) => {
                eprintln!(
                    "diffdrive: DIFFDRIVE_STREAM={other:?} is not one of auto, always, never; \
                     using auto"
                );
                None
            }
        }
    });
    rule.unwrap_or(bytes >= STREAM_FROM_BYTES)
}

/// Ask the CPU to fetch the cache line holding `p` into its caches, without
/// waiting: a software prefetch, a hint that never faults, so `p` may point
/// anywhere (it is never dereferenced). On targets other than x86-64 it does
/// nothing.
#[inline(always)]
pub(super) fn prefetch(p: *const f64) {
    // SAFETY: a prefetch reads nothing the program can observe and never faults,
    // whatever the address (SSE, part of x86-64's baseline).
    #[cfg(target_arch = "x86_64")]
    unsafe {
        std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(p.cast());
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = p;
}

/// Cache lines to prefetch while a tile's rows are written ([`Streamed::write`]):
/// for every 8 entries of the tile, `per_block` values of each lane, lane `l`'s
/// from `from[l]` on. On the streaming path each row's prefetches go right before
/// that row's streaming stores of the same entries, spread over the writes rather
/// than in a burst where the tile's controls are read. A one-state exact step's
/// trajectory, 4096 robots × 1000 steps, 2 threads, the two ways alternated in one
/// process (8 rounds): 2377–2594 → 2652–2661 M robot-steps/s (medians). Prefetches
/// never fault and read nothing observable: the addresses may lie past the values'
/// end.
#[derive(Clone, Copy)]
pub(super) struct Fetch {
    /// Lane `l`'s first value to fetch (never dereferenced).
    pub(super) from: [*const f64; MAX_LANES],
    /// Values of each lane fetched per 8 entries of the tile written (≥ 1).
    pub(super) per_block: usize,
}

impl Fetch {
    /// No lines (the writes that fetch nothing).
    #[cfg_attr(not(any(avx512_kernel, target_has_avx512)), allow(dead_code))]
    const NONE: Self = Self {
        from: [std::ptr::null(); MAX_LANES],
        per_block: 0,
    };

    /// Prefetch the line of lane `l`'s value `b · per_block + q` (value `q` of the
    /// tile's block `b`).
    #[inline(always)]
    fn line(&self, l: usize, b: usize, q: usize) {
        prefetch(self.from[l].wrapping_add(b * self.per_block + q));
    }

    /// Every block's lines of the first `lanes` lanes for a tile of `entries`
    /// entries, at once (the writes that do not stream).
    #[inline(always)]
    fn all(&self, lanes: usize, entries: usize) {
        for l in 0..lanes {
            for b in 0..entries.div_ceil(8) {
                for q in (0..self.per_block).step_by(8) {
                    self.line(l, b, q);
                }
            }
        }
    }
}

/// One block's trajectory rows written tile after tile, in order, by streaming
/// stores when that is on (see the module docs); otherwise (off, another level or
/// width, a partial block) exactly [`lanes_to_rows`]. Holds each lane's last 8
/// values written, which the next tile's first line needs.
#[cfg_attr(not(any(avx512_kernel, target_has_avx512)), allow(dead_code))]
pub(super) struct Streamed {
    /// Lane `l`'s last 8 values so far (valid once `started`).
    carry: [[f64; 8]; MAX_LANES],
    /// Whether a tile has been written by streaming stores.
    started: bool,
    /// Whether the rows are (still) written by streaming stores.
    on: bool,
}

impl Streamed {
    /// A block's writer; `on`: streaming stores wanted ([`streams`]).
    #[inline(always)]
    pub(super) fn new(on: bool) -> Self {
        Self {
            carry: [[0.0; 8]; MAX_LANES],
            started: false,
            on,
        }
    }

    /// The writer of another block's rows, as [`new`](Self::new) makes it but
    /// without clearing the carry (read only once a tile has been written). A
    /// block loop keeps its writers and restarts them for each group: made anew,
    /// their 1 KiB carries were zeroed and moved for every group of 32 robots,
    /// a tenth of a 10-step rollout's time.
    #[inline(always)]
    pub(super) fn restart(&mut self, on: bool) {
        self.started = false;
        self.on = on;
    }

    /// [`lanes_to_rows`] for the block's next tile, whose values start at `rows`
    /// (row `l` at `l · stride`) right after the previous tile's; `last`: the
    /// block's last tile, after which its rows are complete. With `fetch`, its
    /// lines are prefetched along the way ([`Fetch`]).
    ///
    /// # Panics
    /// As [`lanes_to_rows`].
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(super) fn write<R: Real>(
        &mut self,
        level: Option<Level>,
        tile: &[R],
        live: usize,
        rows: &mut [f64],
        stride: usize,
        last: bool,
        fetch: Option<&Fetch>,
    ) {
        #[cfg(any(avx512_kernel, target_has_avx512))]
        if self.on && R::LANES == 8 && live == 8 && level.is_some_and(Level::is_avx512) {
            assert!(
                !tile.is_empty() && 7 * stride + tile.len() <= rows.len(),
                "rows of {} values at stride {stride} beyond {}",
                tile.len(),
                rows.len()
            );
            // A part block ends the streaming stores: the rows go on value by value.
            let flush = last || !tile.len().is_multiple_of(8);
            // SAFETY: the CPU has AVX-512F (a `Level` is only made by detection); the
            // 8 rows of `tile.len()` values at `stride` are inside `rows` (asserted).
            let (at, carry, first) = (rows.as_mut_ptr(), &mut self.carry, !self.started);
            let done = unsafe {
                match fetch {
                    Some(f) => {
                        avx512::stream_rows::<R, true>(tile, at, stride, carry, first, flush, f)
                    }
                    None => avx512::stream_rows::<R, false>(
                        tile,
                        at,
                        stride,
                        carry,
                        first,
                        flush,
                        &Fetch::NONE,
                    ),
                }
            };
            self.started = true;
            self.on = !flush;
            portable_lanes_to_rows(&tile[done..], live, &mut rows[done..], stride);
            return;
        }
        let _ = last;
        if let Some(fetch) = fetch {
            fetch.all(live, tile.len());
        }
        lanes_to_rows(level, tile, live, rows, stride);
    }
}

/// Orders a thread's streaming stores before whatever it does next (they are
/// weakly ordered): one `sfence` when dropped, so on every way out of a block loop.
pub(super) struct Fence;

impl Drop for Fence {
    #[inline]
    fn drop(&mut self) {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: SSE is part of x86-64.
        unsafe {
            std::arch::x86_64::_mm_sfence();
        }
    }
}

/// Read the first entries of `tile` from the rows of its lanes, the inverse of
/// [`lanes_to_rows`]: `tile[c].lane(l)` from `rows[l] + c`. On the AVX-512 (AVX2)
/// level with 8 lanes this moves whole blocks of 8 (4) entries, by vector loads the
/// compiler does not see into (inline assembly), so the rows may be memory that
/// other threads write while it is read; it returns how many entries it filled (a
/// multiple of 8 or 4, or 0 on other levels and widths), and the caller reads the
/// rest.
///
/// # Safety
/// `rows[l] .. rows[l] + tile.len()` is valid for reads for every lane `l <
/// R::LANES`, and written by others, if at all, only through aligned 8-byte stores.
#[inline(always)]
pub(super) unsafe fn rows_to_lanes<R: Real>(
    level: Option<Level>,
    rows: &[*const f64; MAX_LANES],
    tile: &mut [R],
) -> usize {
    #[cfg(any(avx512_kernel, target_has_avx512))]
    if R::LANES == 8 && level.is_some_and(Level::is_avx512) {
        // SAFETY: the CPU has AVX-512F (a `Level` is only made by detection); the
        // rows as the caller guarantees.
        return unsafe { avx512::rows_to_lanes(rows, tile) };
    }
    #[cfg(any(avx2_kernel, target_has_avx2))]
    if R::LANES == 8 && level.is_some_and(Level::is_avx2) {
        // SAFETY: as above, for AVX2.
        return unsafe { avx2::rows_to_lanes(rows, tile) };
    }
    let _ = (level, rows, tile);
    0
}

/// [`lanes_to_rows`] value by value (every level, any width).
#[inline(always)]
fn portable_lanes_to_rows<R: Real>(tile: &[R], live: usize, rows: &mut [f64], stride: usize) {
    for l in 0..live {
        let row = &mut rows[l * stride..][..tile.len()];
        for (c, v) in row.iter_mut().enumerate() {
            *v = tile[c].lane(l);
        }
    }
}

#[cfg(any(avx512_kernel, target_has_avx512))]
mod avx512 {
    use std::arch::x86_64::{
        __m512d, __m512i, _mm512_add_epi64, _mm512_loadu_pd, _mm512_mask_storeu_pd,
        _mm512_permutex2var_pd, _mm512_set_epi64, _mm512_set1_epi64, _mm512_setzero_pd,
        _mm512_shuffle_f64x2, _mm512_storeu_pd, _mm512_stream_pd, _mm512_unpackhi_pd,
        _mm512_unpacklo_pd,
    };

    use crate::lanes::{MAX_LANES, Real};

    /// The 8 × 8 transpose of `m` (`m[i]` lane `j` becomes `out[j]` lane `i`):
    /// pairs within 128-bit blocks, then 128-bit blocks across pairs of
    /// registers, then 256-bit halves.
    #[inline]
    #[target_feature(enable = "avx512f")]
    fn transpose(m: [__m512d; 8]) -> [__m512d; 8] {
        // t[2k] = (m[2k]_0, m[2k+1]_0, m[2k]_2, m[2k+1]_2, ...), t[2k+1] the odd entries.
        let t: [__m512d; 8] = std::array::from_fn(|i| {
            let (a, b) = (m[i & !1], m[i | 1]);
            if i % 2 == 0 {
                _mm512_unpacklo_pd(a, b)
            } else {
                _mm512_unpackhi_pd(a, b)
            }
        });
        // Lanes (0, 1, 8, 9, 4, 5, 12, 13) and (2, 3, 10, 11, 6, 7, 14, 15) of a pair.
        let low = _mm512_set_epi64(13, 12, 5, 4, 9, 8, 1, 0);
        let high = _mm512_set_epi64(15, 14, 7, 6, 11, 10, 3, 2);
        // u[0]: entries 0 and 4 of rows 0-3; u[1]: entries 1, 5; u[2]: 2, 6; u[3]: 3, 7;
        // u[4..8] the same for rows 4-7.
        let u: [__m512d; 8] = std::array::from_fn(|i| {
            let quad = i / 4 * 4;
            let (a, b) = (t[quad + i % 2], t[quad + 2 + i % 2]);
            if i % 4 < 2 {
                _mm512_permutex2var_pd(a, low, b)
            } else {
                _mm512_permutex2var_pd(a, high, b)
            }
        });
        // Entry e of all 8 rows: the low (e < 4) or high half of u[e % 4] and u[4 + e % 4].
        std::array::from_fn(|e| {
            let (a, b) = (u[e % 4], u[4 + e % 4]);
            if e < 4 {
                _mm512_shuffle_f64x2::<0b01_00_01_00>(a, b)
            } else {
                _mm512_shuffle_f64x2::<0b11_10_11_10>(a, b)
            }
        })
    }

    /// [`super::lanes_to_rows`] for a full block of 8 lanes, whole blocks of 8
    /// entries; returns how many entries it wrote.
    ///
    /// # Safety
    /// The CPU has AVX-512F; `R::LANES == 8`; `rows .. rows + 7 · stride +
    /// tile.len()` is valid for writes.
    #[inline]
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn lanes_to_rows<R: Real>(
        tile: &[R],
        rows: *mut f64,
        stride: usize,
    ) -> usize {
        debug_assert_eq!(R::LANES, 8);
        let (blocks, _) = tile.as_chunks::<8>();
        for (b, block) in blocks.iter().enumerate() {
            for (l, col) in columns(block).into_iter().enumerate() {
                // SAFETY: values b·8 .. b·8 + 8 of row l, inside (the caller's contract).
                unsafe { _mm512_storeu_pd(rows.add(l * stride + b * 8), col) };
            }
        }
        blocks.len() * 8
    }

    /// An 8 × 8 block of a tile transposed: entry `i` of lane `l` in lane `i` of
    /// the result's `l`.
    #[inline]
    #[target_feature(enable = "avx512f")]
    fn columns<R: Real>(block: &[R; 8]) -> [__m512d; 8] {
        let m: [__m512d; 8] = std::array::from_fn(|i| {
            let mut lanes = [0.0; 8];
            block[i].store_lanes(&mut lanes);
            // SAFETY: 8 values of a local array.
            unsafe { _mm512_loadu_pd(lanes.as_ptr()) }
        });
        transpose(m)
    }

    /// [`super::Streamed::write`] for a full block of 8 lanes, whole blocks of 8
    /// entries: each row's values, shifted into line position by one permute with
    /// the row's previous 8 (`carry`), go out as whole aligned lines by streaming
    /// stores, except the row's first partial line (`first`: the block's first
    /// tile), written by a masked ordinary store. With `flush`, the values past the
    /// last whole line are written too (a masked ordinary store), else kept in
    /// `carry`. With `FETCH`, row `l`'s lines of `fetch` for block `b` are
    /// prefetched right before its store of block `b`. Returns how many entries
    /// it wrote.
    ///
    /// # Safety
    /// The CPU has AVX-512F; `R::LANES == 8`; `rows .. rows + 7 · stride +
    /// tile.len()` is valid for writes; unless `first`, `carry` holds each row's
    /// 8 values before `rows`, and those rows' lines up to there were written.
    // Compiled twice, with the fetch and without, rather than a branch in one
    // body: with the branch, LLVM kept the row loop rolled and its vectors on
    // the stack (the store path 17 % → 45 % of a one-state model's samples).
    #[inline]
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn stream_rows<R: Real, const FETCH: bool>(
        tile: &[R],
        rows: *mut f64,
        stride: usize,
        carry: &mut [[f64; 8]; MAX_LANES],
        first: bool,
        flush: bool,
        fetch: &super::Fetch,
    ) -> usize {
        debug_assert_eq!(R::LANES, 8);
        let (blocks, _) = tile.as_chunks::<8>();
        // Row l's values start `shift[l]` values into a line (f64s are 8-byte
        // aligned); a whole line at value c − shift holds the previous row values
        // c − shift .. c and the new ones c .. c + 8 − shift, one permute.
        let shift: [usize; 8] =
            std::array::from_fn(|l| rows.wrapping_add(l * stride) as usize / 8 % 8);
        let index: [__m512i; 8] = std::array::from_fn(|l| {
            _mm512_add_epi64(
                _mm512_set_epi64(7, 6, 5, 4, 3, 2, 1, 0),
                _mm512_set1_epi64((8 - shift[l]) as i64),
            )
        });
        let mut before: [__m512d; 8] = std::array::from_fn(|l| {
            if first {
                _mm512_setzero_pd()
            } else {
                // SAFETY: 8 values of the carry.
                unsafe { _mm512_loadu_pd(carry[l].as_ptr()) }
            }
        });
        // Row l's line of block b starts at `line[l] + 8 b`.
        let line: [*mut f64; 8] =
            std::array::from_fn(|l| rows.wrapping_add(l * stride).wrapping_sub(shift[l]));
        // A row's first line is written masked (the block's first tile), the
        // others whole. Two loops, not a branch on `first && b == 0` in one: with
        // the branch, LLVM kept both stores' addresses of every row on the stack.
        let masked = usize::from(first && !blocks.is_empty());
        for (b, block) in blocks.iter().enumerate().take(masked) {
            // SAFETY: the caller's contract (the block's first tile).
            unsafe {
                block_lines::<R, FETCH, true>(block, b, &line, &shift, &index, &mut before, fetch);
            }
        }
        for (b, block) in blocks.iter().enumerate().skip(masked) {
            // SAFETY: the caller's contract (lines past each row's first).
            unsafe {
                block_lines::<R, FETCH, false>(block, b, &line, &shift, &index, &mut before, fetch);
            }
        }
        let done = blocks.len() * 8;
        if flush {
            if !(first && blocks.is_empty()) {
                for l in 0..8 {
                    // The row's last `shift` values, at the start of the next line.
                    let line = rows.wrapping_add(l * stride + done).wrapping_sub(shift[l]);
                    let v = _mm512_permutex2var_pd(before[l], index[l], before[l]);
                    // SAFETY: the unmasked values are row values done − shift ..
                    // done, written by this block (the caller's contract); the rest
                    // are not accessed.
                    unsafe { _mm512_mask_storeu_pd(line, (1u8 << shift[l]) - 1, v) };
                }
            }
        } else {
            for l in 0..8 {
                // SAFETY: 8 values of the carry.
                unsafe { _mm512_storeu_pd(carry[l].as_mut_ptr(), before[l]) };
            }
        }
        done
    }

    /// Block `b` of a tile ([`stream_rows`]): each row's values shifted into
    /// line position (one permute with `before`, which then holds the block) and
    /// written as the line at `line[l] + 8 b`, masked to the row's values if
    /// `MASKED` (the row's first line), else whole by a streaming store; with
    /// `FETCH`, the row's lines of `fetch` for the block first.
    ///
    /// # Safety
    /// The CPU has AVX-512F; as [`stream_rows`] for the lines written: unless
    /// `MASKED`, `line[l] + 8 b` is a whole line of row `l`'s values, aligned.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    #[target_feature(enable = "avx512f")]
    unsafe fn block_lines<R: Real, const FETCH: bool, const MASKED: bool>(
        block: &[R; 8],
        b: usize,
        line: &[*mut f64; 8],
        shift: &[usize; 8],
        index: &[__m512i; 8],
        before: &mut [__m512d; 8],
        fetch: &super::Fetch,
    ) {
        let cols = columns(block);
        for l in 0..8 {
            if FETCH {
                fetch.line(l, b, 0);
            }
            let at = line[l].wrapping_add(b * 8);
            let v = _mm512_permutex2var_pd(before[l], index[l], cols[l]);
            if MASKED {
                // The row's first line: its values 0 .. 8 − shift only (the line's
                // first `shift` values belong to the row's start or the row
                // before, not written here).
                // SAFETY: the unmasked values are the row's first, inside (the
                // caller's contract); masked ones are not accessed.
                unsafe { _mm512_mask_storeu_pd(at, 0xff << shift[l], v) };
            } else {
                debug_assert!((at as usize).is_multiple_of(64));
                // SAFETY: a whole 64-byte aligned line of the row's values, all
                // inside (the caller's contract; values before this block are the
                // row's previous ones, from `before`).
                unsafe { _mm512_stream_pd(at, v) };
            }
            before[l] = cols[l];
        }
        if FETCH && fetch.per_block > 8 {
            // The block's further lines of each row (more than 8 inputs per 8
            // state values).
            for l in 0..8 {
                for q in (8..fetch.per_block).step_by(8) {
                    fetch.line(l, b, q);
                }
            }
        }
    }

    /// [`super::rows_to_lanes`] for 8 lanes.
    ///
    /// # Safety
    /// As [`super::rows_to_lanes`]; the CPU has AVX-512F; `R::LANES == 8`.
    #[inline]
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn rows_to_lanes<R: Real>(
        rows: &[*const f64; MAX_LANES],
        tile: &mut [R],
    ) -> usize {
        debug_assert_eq!(R::LANES, 8);
        let (blocks, _) = tile.as_chunks_mut::<8>();
        for (b, block) in blocks.iter_mut().enumerate() {
            // m[l]: values b·8 .. b·8 + 8 of lane l's row.
            // SAFETY: inside the rows (the caller's contract).
            let m: [__m512d; 8] = std::array::from_fn(|l| unsafe { load(rows[l].add(b * 8)) });
            for (entry, col) in block.iter_mut().zip(transpose(m)) {
                let mut lanes = [0.0; 8];
                // SAFETY: 8 values of a local array.
                unsafe { _mm512_storeu_pd(lanes.as_mut_ptr(), col) };
                *entry = R::from_fn(|l| lanes[l]);
            }
        }
        blocks.len() * 8
    }

    /// The 8 values at `p`, by one vector load in inline assembly. Memory another
    /// thread may write is read by relaxed atomic loads elsewhere in the engine;
    /// there is no 64-byte atomic load, and a plain Rust load of racing memory would
    /// be undefined behaviour, so the load is one the compiler cannot see into. On
    /// x86-64 an aligned 8-byte element of a vector load is never torn.
    ///
    /// # Safety
    /// `p .. p + 8` is valid for reads; the CPU has AVX-512F.
    #[inline]
    #[target_feature(enable = "avx512f")]
    unsafe fn load(p: *const f64) -> __m512d {
        let v: __m512d;
        // SAFETY: the caller's contract; the instruction reads 64 bytes at `p`.
        unsafe {
            std::arch::asm!(
                "vmovupd {v}, zmmword ptr [{p}]",
                p = in(reg) p,
                v = out(zmm_reg) v,
                options(pure, readonly, nostack, preserves_flags),
            );
        }
        v
    }
}

#[cfg(any(avx2_kernel, target_has_avx2))]
mod avx2 {
    use std::arch::x86_64::{
        __m256d, _mm256_loadu_pd, _mm256_permute2f128_pd, _mm256_storeu_pd, _mm256_unpackhi_pd,
        _mm256_unpacklo_pd,
    };

    use crate::lanes::{MAX_LANES, Real};

    /// The 4 × 4 transpose of `m` (`m[i]` lane `j` becomes `out[j]` lane `i`): pairs
    /// within 128-bit halves, then halves across pairs of registers.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn transpose(m: [__m256d; 4]) -> [__m256d; 4] {
        let t = [
            _mm256_unpacklo_pd(m[0], m[1]),
            _mm256_unpackhi_pd(m[0], m[1]),
            _mm256_unpacklo_pd(m[2], m[3]),
            _mm256_unpackhi_pd(m[2], m[3]),
        ];
        [
            _mm256_permute2f128_pd::<0x20>(t[0], t[2]),
            _mm256_permute2f128_pd::<0x20>(t[1], t[3]),
            _mm256_permute2f128_pd::<0x31>(t[0], t[2]),
            _mm256_permute2f128_pd::<0x31>(t[1], t[3]),
        ]
    }

    /// [`super::lanes_to_rows`] for a full block of 8 lanes, whole blocks of 4
    /// entries; returns how many entries it wrote.
    ///
    /// # Safety
    /// The CPU has AVX2; `R::LANES == 8`; `rows .. rows + 7 · stride + tile.len()`
    /// is valid for writes.
    #[inline]
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn lanes_to_rows<R: Real>(
        tile: &[R],
        rows: *mut f64,
        stride: usize,
    ) -> usize {
        debug_assert_eq!(R::LANES, 8);
        let (blocks, _) = tile.as_chunks::<4>();
        for (b, block) in blocks.iter().enumerate() {
            // Each entry's 8 lanes, stored once for both halves.
            let mut all = [[0.0; 8]; 4];
            for (lanes, entry) in all.iter_mut().zip(block) {
                entry.store_lanes(lanes);
            }
            for half in 0..2 {
                let m: [__m256d; 4] = std::array::from_fn(|i| {
                    // SAFETY: 4 values of a local array.
                    unsafe { _mm256_loadu_pd(all[i][4 * half..].as_ptr()) }
                });
                for (j, col) in transpose(m).into_iter().enumerate() {
                    let row = 4 * half + j;
                    // SAFETY: values b·4 .. b·4 + 4 of the row, inside (the caller's
                    // contract).
                    unsafe { _mm256_storeu_pd(rows.add(row * stride + b * 4), col) };
                }
            }
        }
        blocks.len() * 4
    }

    /// [`super::rows_to_lanes`] for 8 lanes, in blocks of 4 entries.
    ///
    /// # Safety
    /// As [`super::rows_to_lanes`]; the CPU has AVX2; `R::LANES == 8`.
    #[inline]
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn rows_to_lanes<R: Real>(
        rows: &[*const f64; MAX_LANES],
        tile: &mut [R],
    ) -> usize {
        debug_assert_eq!(R::LANES, 8);
        let (blocks, _) = tile.as_chunks_mut::<4>();
        for (b, block) in blocks.iter_mut().enumerate() {
            let mut entries = [[0.0; 8]; 4];
            for half in 0..2 {
                // m[j]: values b·4 .. b·4 + 4 of lane 4·half + j's row.
                // SAFETY: inside the rows (the caller's contract).
                let m: [__m256d; 4] =
                    std::array::from_fn(|j| unsafe { load(rows[4 * half + j].add(b * 4)) });
                for (i, col) in transpose(m).into_iter().enumerate() {
                    // SAFETY: 4 values of a local array.
                    unsafe { _mm256_storeu_pd(entries[i][4 * half..].as_mut_ptr(), col) };
                }
            }
            for (entry, lanes) in block.iter_mut().zip(entries) {
                *entry = R::from_fn(|l| lanes[l]);
            }
        }
        blocks.len() * 4
    }

    /// The 4 values at `p`, by one vector load in inline assembly (why: as the
    /// AVX-512 level's `load`).
    ///
    /// # Safety
    /// `p .. p + 4` is valid for reads; the CPU has AVX2.
    #[inline]
    #[target_feature(enable = "avx2")]
    unsafe fn load(p: *const f64) -> __m256d {
        let v: __m256d;
        // SAFETY: the caller's contract; the instruction reads 32 bytes at `p`.
        unsafe {
            std::arch::asm!(
                "vmovupd {v}, ymmword ptr [{p}]",
                p = in(reg) p,
                v = out(ymm_reg) v,
                options(pure, readonly, nostack, preserves_flags),
            );
        }
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lanes::Lanes;

    /// A tile whose every value says where it came from: entry c, lane l.
    fn tile(entries: usize) -> Vec<Lanes<8>> {
        (0..entries)
            .map(|c| Lanes(std::array::from_fn(|l| (100 * c + l) as f64 + 0.5)))
            .collect()
    }

    /// Every level writes exactly the portable loop's values, for full and partial
    /// blocks, tiles of 1 to 33 entries (a whole number of 8 × 8 blocks and not),
    /// and leaves every value outside the rows alone.
    #[test]
    fn every_level_writes_what_the_portable_loop_writes() {
        let mut levels: Vec<Option<Level>> = Level::available().into_iter().map(Some).collect();
        levels.push(None);
        for entries in [1, 7, 8, 9, 16, 31, 32, 33] {
            let t = tile(entries);
            for live in [1, 5, 8] {
                let stride = entries + 3;
                let len = (live - 1) * stride + entries + 2;
                let mut want = vec![-1.0; len];
                portable_lanes_to_rows(&t, live, &mut want, stride);
                for l in 0..live {
                    for c in 0..entries {
                        assert_eq!(want[l * stride + c], (100 * c + l) as f64 + 0.5);
                    }
                }
                for &level in &levels {
                    let mut got = vec![-1.0; len];
                    lanes_to_rows(level, &t, live, &mut got, stride);
                    assert_eq!(got, want, "{level:?}, {entries} entries, {live} live");
                }
            }
        }
    }

    /// Every level reads exactly the values it claims, each from its lane's row,
    /// in whole blocks only, and leaves the entries it did not fill alone.
    #[test]
    fn every_level_reads_whole_blocks_from_the_rows() {
        let mut levels: Vec<Option<Level>> = Level::available().into_iter().map(Some).collect();
        levels.push(None);
        for entries in [1, 3, 4, 7, 8, 9, 31, 32, 33, 64] {
            // Row l holds 1000 l + c + 0.25 at value c, rows 37 values apart.
            let values: Vec<f64> = (0..8 * 37 + 64)
                .map(|i| (1000 * (i / 37) + i % 37) as f64 + 0.25)
                .collect();
            let rows: [*const f64; MAX_LANES] =
                std::array::from_fn(|l| values.as_ptr().wrapping_add(37 * l.min(7)));
            for &level in &levels {
                let mut tile = vec![Lanes::<8>::splat(-1.0); entries];
                // SAFETY: rows 0-7 hold at least 37 + 64 > `entries` values each.
                let done = unsafe { rows_to_lanes(level, &rows, &mut tile) };
                let block = match level {
                    Some(l) if l.is_avx512() => 8,
                    Some(l) if l.is_avx2() => 4,
                    _ => 0,
                };
                assert_eq!(done, entries / block.max(1) * block, "{level:?}, {entries}");
                for (c, v) in tile.iter().enumerate() {
                    for l in 0..8 {
                        let want = if c < done { values[37 * l + c] } else { -1.0 };
                        assert_eq!(v.lane(l), want, "{level:?}, entry {c}, lane {l}");
                    }
                }
            }
        }
    }

    /// A block's trajectory written tile by tile with streaming stores on is the
    /// trajectory the ordinary writes give, value for value, and nothing outside its
    /// rows changes: every shift of the rows in their lines (rows 8 values apart in
    /// line position or not), states of 1, 2, 3 and 5 values, rollouts of 1 to 100
    /// steps (tiles of 32 steps, the last a whole number of 8 values or not), on
    /// every level (those without streaming stores write as `lanes_to_rows`), with
    /// and without prefetches along the way ([`Fetch`], of 4, 8 and 24 values per
    /// block, reaching past the end of the values they point into).
    #[test]
    fn streamed_rows_are_the_rows_lanes_to_rows_writes() {
        let mut levels: Vec<Option<Level>> = Level::available().into_iter().map(Some).collect();
        levels.push(None);
        const TILE: usize = 32;
        for nx in [1, 2, 3, 5] {
            for steps in [1, 3, 7, 8, 31, 32, 33, 64, 100] {
                let trajectory: Vec<Lanes<8>> = tile(steps * nx);
                for extra in [0, 7, 8] {
                    // Row stride (T + 1)·nx, or rounded up to line multiples.
                    let stride = (steps + 1) * nx + extra;
                    for offset in 0..8 {
                        let len = 8 * stride + 16;
                        let mut want = vec![-1.0; len + 16];
                        let mut got = vec![-1.0; len + 16];
                        // The rows begin `offset` values into a line.
                        let aligned = |v: &Vec<f64>| (8 - v.as_ptr() as usize / 8 % 8) % 8;
                        let (a, b) = (aligned(&want) + offset, aligned(&got) + offset);
                        let controls = [0.5; 64];
                        let fetches = [None, Some(4), Some(8), Some(24)].map(|per_block| {
                            per_block.map(|per_block| Fetch {
                                from: std::array::from_fn(|l| controls[8 * (l % 8)..].as_ptr()),
                                per_block,
                            })
                        });
                        for (level, fetch) in levels
                            .iter()
                            .flat_map(|&level| fetches.iter().map(move |f| (level, f)))
                        {
                            want.fill(-1.0);
                            got.fill(-1.0);
                            let mut streamed = Streamed::new(true);
                            for k0 in (0..steps).step_by(TILE) {
                                let n = TILE.min(steps - k0);
                                let values = &trajectory[k0 * nx..(k0 + n) * nx];
                                let at = (k0 + 1) * nx;
                                lanes_to_rows(level, values, 8, &mut want[a + at..], stride);
                                let last = k0 + n == steps;
                                let rows = &mut got[b + at..];
                                streamed.write(
                                    level,
                                    values,
                                    8,
                                    rows,
                                    stride,
                                    last,
                                    fetch.as_ref(),
                                );
                            }
                            drop(Fence);
                            assert!(
                                want[a..a + len] == got[b..b + len],
                                "{level:?}: nx {nx}, {steps} steps, stride {stride}, offset {offset}, \
                                 fetch {:?}",
                                fetch.map(|f| f.per_block)
                            );
                            assert!(got[..b].iter().all(|&v| v == -1.0));
                            assert!(got[b + len..].iter().all(|&v| v == -1.0));
                        }
                    }
                }
            }
        }
    }

    /// A partial block, or streaming off, writes as `lanes_to_rows` too.
    #[test]
    fn streamed_partial_blocks_and_off_write_as_lanes_to_rows() {
        let level = Level::available().first().copied();
        let t = tile(40);
        for (on, live) in [(true, 5), (false, 8), (false, 3)] {
            let mut want = vec![-1.0; 8 * 50];
            let mut got = vec![-1.0; 8 * 50];
            lanes_to_rows(level, &t[..32], live, &mut want[1..], 50);
            lanes_to_rows(level, &t[32..], live, &mut want[33..], 50);
            let mut streamed = Streamed::new(on);
            streamed.write(level, &t[..32], live, &mut got[1..], 50, false, None);
            streamed.write(level, &t[32..], live, &mut got[33..], 50, true, None);
            assert_eq!(got, want, "on {on}, {live} live");
        }
    }

    #[test]
    #[should_panic(expected = "beyond")]
    fn rows_beyond_the_buffer_panic() {
        let t = tile(8);
        let mut rows = vec![0.0; 7 * 10 + 7];
        lanes_to_rows(Level::available().first().copied(), &t, 8, &mut rows, 10);
    }
}
