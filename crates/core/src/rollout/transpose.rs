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
        __m512d, _mm512_loadu_pd, _mm512_permutex2var_pd, _mm512_set_epi64, _mm512_shuffle_f64x2,
        _mm512_storeu_pd, _mm512_unpackhi_pd, _mm512_unpacklo_pd,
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
            let m: [__m512d; 8] = std::array::from_fn(|i| {
                let lanes: [f64; 8] = std::array::from_fn(|l| block[i].lane(l));
                // SAFETY: 8 values of a local array.
                unsafe { _mm512_loadu_pd(lanes.as_ptr()) }
            });
            let cols = transpose(m);
            for (l, col) in cols.into_iter().enumerate() {
                // SAFETY: values b·8 .. b·8 + 8 of row l, inside (the caller's contract).
                unsafe { _mm512_storeu_pd(rows.add(l * stride + b * 8), col) };
            }
        }
        blocks.len() * 8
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
            for half in 0..2 {
                let m: [__m256d; 4] = std::array::from_fn(|i| {
                    let lanes: [f64; 4] = std::array::from_fn(|l| block[i].lane(4 * half + l));
                    // SAFETY: 4 values of a local array.
                    unsafe { _mm256_loadu_pd(lanes.as_ptr()) }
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

    #[test]
    #[should_panic(expected = "beyond")]
    fn rows_beyond_the_buffer_panic() {
        let t = tile(8);
        let mut rows = vec![0.0; 7 * 10 + 7];
        lanes_to_rows(Level::available().first().copied(), &t, 8, &mut rows, 10);
    }
}
