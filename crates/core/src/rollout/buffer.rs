//! [`OutputBuffer`]: zeroed memory for a rollout's output, on huge pages where the OS
//! offers them.
//!
//! A trajectory output is large (W1's is 96 MiB) and freshly allocated for each call,
//! so the first touch of every page is a page fault in which the kernel zeroes the
//! page. With 4 KiB pages that is one fault per 512 values; on Linux the buffer is
//! mapped directly and marked with `madvise(MADV_HUGEPAGE)` (honoured when
//! `/sys/kernel/mm/transparent_hugepage/enabled` is `always` or `madvise`), which
//! makes it one fault per 2 MiB. Measured on W1 mode A (2 threads): 61 ms of CPU time
//! with 4 KiB pages, 37 ms on huge pages. NumPy does the same for its large arrays,
//! so a Rust caller gets what a Python caller gets.
//!
//! Even on huge pages the kernel zeroes every page of a fresh mapping, and in a
//! virtual machine the host may have to back it first: a rollout that writes 98 MiB
//! spent up to half its time in those faults. So the mapping of a dropped buffer is
//! kept as a *spare* (at most [`MAX_SPARES`](map::MAX_SPARES), the most recent), and
//! [`OutputBuffer::recycled`] (the Python package's outputs) hands one out again
//! when it fits, its pages still resident. Spares of up to [`RESIDENT_SPARE_BYTES`](map::RESIDENT_SPARE_BYTES)
//! in all are kept as they are; beyond that budget the oldest are advised
//! `MADV_FREE`: under memory pressure the kernel may take their pages back (a later
//! reuse then faults in zeros again), otherwise they stay. The advice is not free:
//! the kernel flushes the pages' TLB entries when it is given, and a reused spare's
//! every page must then be written once before a Rust reference may see it (the
//! write cancels the advice): a one-state model's rollout into a reused 33 MB
//! trajectory ran at 1364–1472 M robot-steps/s with every spare advised, and at
//! 1648–1993 with the budget, level with the same rollout into `out=` (through
//! Python, alternated builds). General-purpose allocators return blocks this large
//! to the OS at once (glibc) or after a few milliseconds (jemalloc, mimalloc), which
//! is why this one cache is written here. Through Python, 2 threads, a fresh
//! against a recycled output per call (M robot-steps/s, two alternated rounds): W2
//! mode A (164 MB) 76/127 → 114/166, the master-slave exact step's mode A (66 MB)
//! 503/606 → 649/808.

use std::ops::{Deref, DerefMut};

#[cfg_attr(
    not(all(target_os = "linux", target_arch = "x86_64", not(miri))),
    allow(dead_code)
)]
/// Outputs from this size (bytes) up are mapped on huge pages: below it the faults
/// cost little and the allocator's zeroed memory is as good.
const MAP_FROM_BYTES: usize = 4 << 20;

/// A zero-filled, owned buffer of `f64` that dereferences to `[f64]`, from
/// [`Batch::zeroed_output`](super::Batch::zeroed_output).
///
/// Large buffers (4 MiB and more) on Linux x86-64 are anonymous memory mappings
/// starting on a 2 MiB boundary and advised for transparent huge pages; everything
/// else (small buffers, other systems, or a mapping the OS refuses) is a `Vec<f64>`
/// from the allocator's zeroed memory. Either way the pages are first touched by
/// whoever writes them, so a rollout's threads fault them in parallel.
///
/// When a mapped buffer is dropped its mapping is kept as a *spare* (the two most
/// recent, each up to 2 GiB; beyond 384 MiB of them in all, the oldest advised
/// `MADV_FREE` so that the kernel may take their pages back under memory pressure);
/// [`recycled`](Self::recycled) hands a spare out again with its pages still
/// resident, so a loop of rollouts does not wait for the kernel to zero (and, in a
/// virtual machine, the host to back) fresh pages each call. The Python package's rollout outputs are recycled buffers.
pub struct OutputBuffer {
    storage: Storage,
}

enum Storage {
    Heap(Vec<f64>),
    #[cfg(all(target_os = "linux", target_arch = "x86_64", not(miri)))]
    Mapped(map::Mapping),
}

impl OutputBuffer {
    /// A mapped buffer of `len` values whose contents are unspecified, for an
    /// output its caller overwrites whole before reading it (a rollout's: every
    /// value of a successful rollout is written): a spare mapping (see
    /// [`OutputBuffer`]) when one holds `len` values and at most four times as many,
    /// its contents then those of the buffer it belonged to (or zeros where the
    /// kernel took a page back), else a new mapping. `None` below 4 MiB, on systems
    /// without these mappings and when the OS refuses one: the caller's own
    /// allocator is then as good, and no memory was allocated.
    pub fn recycled(len: usize) -> Option<Self> {
        #[cfg(all(target_os = "linux", target_arch = "x86_64", not(miri)))]
        if len.saturating_mul(8) >= MAP_FROM_BYTES {
            let mapping = map::spare(len).or_else(|| map::Mapping::zeroed(len))?;
            return Some(Self {
                storage: Storage::Mapped(mapping),
            });
        }
        let _ = len;
        None
    }

    /// `len` zeros.
    pub(crate) fn zeroed(len: usize) -> Self {
        #[cfg(all(target_os = "linux", target_arch = "x86_64", not(miri)))]
        if len.saturating_mul(8) >= MAP_FROM_BYTES
            && let Some(mapping) = map::Mapping::zeroed(len)
        {
            return Self {
                storage: Storage::Mapped(mapping),
            };
        }
        Self {
            storage: Storage::Heap(vec![0.0; len]),
        }
    }

    /// Whether the buffer is an OS mapping advised for huge pages (rather than heap
    /// memory).
    pub fn is_mapped(&self) -> bool {
        match self.storage {
            Storage::Heap(_) => false,
            #[cfg(all(target_os = "linux", target_arch = "x86_64", not(miri)))]
            Storage::Mapped(_) => true,
        }
    }

    /// The values as a `Vec<f64>` (a copy when the buffer is mapped).
    pub fn into_vec(mut self) -> Vec<f64> {
        match &mut self.storage {
            Storage::Heap(v) => std::mem::take(v),
            #[cfg(all(target_os = "linux", target_arch = "x86_64", not(miri)))]
            Storage::Mapped(m) => m.as_slice().to_vec(),
        }
    }
}

/// A mapped buffer's mapping becomes a spare (see [`OutputBuffer`]).
impl Drop for OutputBuffer {
    fn drop(&mut self) {
        #[cfg(all(target_os = "linux", target_arch = "x86_64", not(miri)))]
        if let Storage::Mapped(m) = std::mem::replace(&mut self.storage, Storage::Heap(Vec::new()))
        {
            map::keep(m);
        }
    }
}

impl Deref for OutputBuffer {
    type Target = [f64];
    fn deref(&self) -> &[f64] {
        match &self.storage {
            Storage::Heap(v) => v,
            #[cfg(all(target_os = "linux", target_arch = "x86_64", not(miri)))]
            Storage::Mapped(m) => m.as_slice(),
        }
    }
}

impl DerefMut for OutputBuffer {
    fn deref_mut(&mut self) -> &mut [f64] {
        match &mut self.storage {
            Storage::Heap(v) => v,
            #[cfg(all(target_os = "linux", target_arch = "x86_64", not(miri)))]
            Storage::Mapped(m) => m.as_mut_slice(),
        }
    }
}

/// Equal values (bit patterns aside: `0.0 == -0.0`, NaN is unequal), whatever the
/// storage.
impl PartialEq for OutputBuffer {
    fn eq(&self, other: &Self) -> bool {
        **self == **other
    }
}

impl Clone for OutputBuffer {
    fn clone(&self) -> Self {
        let mut copy = Self::zeroed(self.len());
        copy.copy_from_slice(self);
        copy
    }
}

impl std::fmt::Debug for OutputBuffer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("OutputBuffer")
            .field("len", &self.len())
            .field("mapped", &self.is_mapped())
            .finish()
    }
}

#[cfg(all(target_os = "linux", target_arch = "x86_64", not(miri)))]
mod map {
    //! The mapping itself comes from `memmap2` (anonymous private memory, the
    //! `madvise` advice); what is left here is the 2 MiB alignment and the view of
    //! the bytes as `f64`.
    use std::sync::{Mutex, MutexGuard};

    use memmap2::{Advice, MmapMut, MmapOptions, UncheckedAdvice};

    /// The transparent huge page size of x86-64.
    const HUGE_PAGE: usize = 2 << 20;
    /// The most spare mappings kept (see the module docs): two, so that a loop that
    /// keeps its last result while computing the next reuses both.
    pub(super) const MAX_SPARES: usize = 2;

    /// Mappings larger than this (bytes) are unmapped when dropped, not kept.
    pub(super) const MAX_SPARE_BYTES: usize = 2 << 30;

    /// Spares of up to this many bytes in all stay resident as they are; the rest
    /// are advised `MADV_FREE` (see the module docs). Twice the largest trajectory
    /// of the benchmark workloads (W2's, 164 MB), so that a loop of rollouts of that
    /// size keeps its output's pages.
    pub(super) const RESIDENT_SPARE_BYTES: usize = 384 << 20;

    /// The base page size: a spare's pages are written once each when it is reused.
    const PAGE: usize = 4096;

    /// The spare mappings, the most recently dropped last.
    static SPARES: Mutex<Vec<Mapping>> = Mutex::new(Vec::new());

    /// The spares, whatever a thread that panicked while holding them left (a list
    /// of whole mappings, valid at every step).
    fn spares() -> MutexGuard<'static, Vec<Mapping>> {
        SPARES.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Keep `m` as a spare, unmapping the oldest beyond [`MAX_SPARES`] and any
    /// larger than [`MAX_SPARE_BYTES`].
    pub(super) fn keep(m: Mapping) {
        let bytes = 8 * m.capacity();
        if bytes > MAX_SPARE_BYTES {
            return;
        }
        let evicted = {
            let mut spares = spares();
            spares.push(m);
            let extra = spares.len().saturating_sub(MAX_SPARES);
            let evicted = spares.drain(..extra).collect::<Vec<_>>();
            // The newest stay resident up to the budget, the older are advised.
            let mut resident = 0;
            for m in spares.iter_mut().rev() {
                resident += 8 * m.capacity();
                if resident > RESIDENT_SPARE_BYTES && !m.lazy {
                    m.free_lazily();
                }
            }
            evicted
        };
        drop(evicted); // unmapped outside the lock
    }

    /// Unmap every spare (for tests that count them).
    #[cfg(test)]
    pub(super) fn clear() {
        let all = std::mem::take(&mut *spares());
        drop(all);
    }

    /// Which spares, oldest first, are advised `MADV_FREE` (for the tests).
    #[cfg(test)]
    pub(super) fn lazy() -> Vec<bool> {
        spares().iter().map(|m| m.lazy).collect()
    }

    /// The most recent spare that holds `len` values and at most four times as
    /// many, resized to `len`; if it was advised `MADV_FREE`, its pages are written
    /// once each first (see `keep`).
    pub(super) fn spare(len: usize) -> Option<Mapping> {
        let mut m = {
            let mut spares = spares();
            let at = spares
                .iter()
                .rposition(|m| m.capacity() >= len && m.capacity() / 4 <= len)?;
            spares.remove(at)
        };
        m.len = len;
        if !std::mem::take(&mut m.lazy) {
            return Some(m);
        }
        let bytes = &mut m.map[m.offset..m.offset + 8 * len];
        for page in bytes.chunks_mut(PAGE) {
            // A write cancels the page's `MADV_FREE`: its contents are stable from
            // here on (the earlier values, or zeros if the kernel took it back). The
            // byte written is the one read (volatile, so that the write is made).
            let first = &mut page[0];
            // SAFETY: `first` is a valid, aligned, exclusive reference.
            unsafe { std::ptr::write_volatile(first, std::ptr::read_volatile(first)) };
        }
        Some(m)
    }

    /// An anonymous private mapping holding `len` `f64` from a 2 MiB boundary, owned.
    pub(super) struct Mapping {
        /// The whole reservation: the buffer plus up to 2 MiB before it, to align it.
        /// The bytes outside the buffer are never touched, so they take no memory.
        map: MmapMut,
        /// Byte offset of the buffer in `map`: `map.as_ptr() + offset` is a multiple
        /// of 2 MiB.
        offset: usize,
        len: usize,
        /// Advised `MADV_FREE` since its pages were last written: the kernel may
        /// replace any of them by a zero page until it is written again.
        lazy: bool,
    }

    impl Mapping {
        /// How many `f64` the mapping holds from its 2 MiB boundary.
        fn capacity(&self) -> usize {
            (self.map.len() - self.offset) / 8
        }

        /// `len` zeros, or `None` when the OS refuses the mapping.
        pub(super) fn zeroed(len: usize) -> Option<Self> {
            let bytes = len.checked_mul(8)?;
            let reserve = bytes.checked_add(HUGE_PAGE)?;
            let mut map = MmapOptions::new().len(reserve).map_anon().ok()?;
            let start = map.as_mut_ptr() as usize;
            let offset = start.checked_next_multiple_of(HUGE_PAGE)? - start;
            // A refusal (huge pages disabled, an old kernel) leaves ordinary pages,
            // which is fine: the advice only changes the fault granularity.
            let _ = map.advise_range(Advice::HugePage, offset, bytes);
            Some(Self {
                map,
                offset,
                len,
                lazy: false,
            })
        }

        /// Advise the whole mapping `MADV_FREE` (a spare beyond the resident
        /// budget).
        fn free_lazily(&mut self) {
            let bytes = 8 * self.capacity();
            // SAFETY: `MADV_FREE` lets the kernel replace the pages of the range by
            // zero pages until each is next written. No reference into the mapping
            // outlives the buffer that owned it (a spare has no owner), and `spare`
            // writes every page of a `lazy` mapping before it hands it out again,
            // so no Rust reference ever sees a value change. An error (a kernel
            // before 4.5) leaves the pages as they are.
            let _ = unsafe {
                self.map
                    .unchecked_advise_range(UncheckedAdvice::Free, self.offset, bytes)
            };
            self.lazy = true;
        }

        pub(super) fn as_slice(&self) -> &[f64] {
            let bytes = &self.map[self.offset..self.offset + 8 * self.len];
            // SAFETY: `bytes` is a borrow of `8 * len` bytes of the mapping owned by
            // `self` (the range is in bounds: `zeroed` reserved `offset + 8 len`
            // bytes and more, and the index above checks it), starting on a 2 MiB
            // (so 8-byte) boundary; every bit pattern is a valid `f64`, the kernel
            // zero-filled the pages (0.0), and a reused spare's pages were either
            // never advised `MADV_FREE` or written since (`spare`), so no value
            // changes under the slice. The slice borrows `self`.
            unsafe { std::slice::from_raw_parts(bytes.as_ptr().cast::<f64>(), self.len) }
        }

        pub(super) fn as_mut_slice(&mut self) -> &mut [f64] {
            let bytes = &mut self.map[self.offset..self.offset + 8 * self.len];
            // SAFETY: as in `as_slice`; the slice is made from a unique borrow of the
            // bytes (from `&mut self`), so it is the only access while it lives.
            unsafe { std::slice::from_raw_parts_mut(bytes.as_mut_ptr().cast::<f64>(), self.len) }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The spares are one list per process: the tests that drop mappings take turns.
    static SPARES_IN_USE: std::sync::Mutex<()> = std::sync::Mutex::new(());

    #[test]
    fn buffers_are_zero_and_writable_at_every_size() {
        let _turn = SPARES_IN_USE.lock().unwrap_or_else(|e| e.into_inner());
        for len in [
            0,
            1,
            1000,
            MAP_FROM_BYTES / 8 - 1,
            MAP_FROM_BYTES / 8,
            3_000_001,
        ] {
            let mut b = OutputBuffer::zeroed(len);
            assert_eq!(b.len(), len);
            assert!(b.iter().all(|&v| v.to_bits() == 0), "len {len}: not zero");
            for (i, v) in b.iter_mut().enumerate() {
                *v = i as f64;
            }
            assert!(b.iter().enumerate().all(|(i, &v)| v == i as f64));
            let v = b.into_vec();
            assert_eq!(v.len(), len);
            assert!(v.iter().enumerate().all(|(i, &x)| x == i as f64));
        }
    }

    #[cfg(all(target_os = "linux", target_arch = "x86_64", not(miri)))]
    #[test]
    fn large_buffers_are_huge_page_aligned_mappings() {
        let _turn = SPARES_IN_USE.lock().unwrap_or_else(|e| e.into_inner());
        let b = OutputBuffer::zeroed(MAP_FROM_BYTES / 8);
        assert!(b.is_mapped());
        assert_eq!(b.as_ptr() as usize % (2 << 20), 0);
        assert!(!OutputBuffer::zeroed(1000).is_mapped());
    }

    /// A dropped mapping is handed out again by `recycled` (its values kept: it is
    /// within the resident budget), only for a length it holds and not four times
    /// smaller, and only the two most recent are kept.
    #[cfg(all(target_os = "linux", target_arch = "x86_64", not(miri)))]
    #[test]
    fn dropped_mappings_are_recycled_two_at_most() {
        let _turn = SPARES_IN_USE.lock().unwrap_or_else(|e| e.into_inner());
        map::clear();
        // Large enough that a fifth of it is still mapped.
        let len = 5 * (MAP_FROM_BYTES / 8) + 12_345;
        let mut a = OutputBuffer::zeroed(len);
        for (i, v) in a.iter_mut().enumerate() {
            *v = i as f64 + 0.5;
        }
        let at = a.as_ptr();
        drop(a);
        let b = OutputBuffer::recycled(len - 7).unwrap();
        assert!(b.is_mapped());
        assert_eq!((b.as_ptr(), b.len()), (at, len - 7));
        assert_eq!(map::lazy(), []);
        for (i, &v) in b.iter().enumerate() {
            assert_eq!(v, i as f64 + 0.5, "value {i}");
        }
        drop(b);
        // Too small for it, then four times smaller than it: new zeroed mappings.
        // (Kept to the end, so that `a`'s stays the only fitting spare.)
        let mut kept = Vec::new();
        for other in [2 * len, len / 5] {
            let c = OutputBuffer::recycled(other).unwrap();
            assert!(
                c.is_mapped() && c.as_ptr() != at && c.len() == other,
                "{other}"
            );
            assert!(c.iter().all(|&v| v.to_bits() == 0));
            kept.push(c);
        }
        assert_eq!(OutputBuffer::recycled(len).unwrap().as_ptr(), at);
        assert!(
            OutputBuffer::recycled(1000).is_none(),
            "small: the caller's allocator"
        );
        // Of three dropped, the last two come back, the newest first.
        let three: Vec<OutputBuffer> = (0..3).map(|_| OutputBuffer::zeroed(len)).collect();
        let starts: Vec<_> = three.iter().map(|b| b.as_ptr()).collect();
        drop(three);
        let again: Vec<OutputBuffer> = (0..3)
            .map(|_| OutputBuffer::recycled(len).unwrap())
            .collect();
        assert_eq!(again[0].as_ptr(), starts[2]);
        assert_eq!(again[1].as_ptr(), starts[1]);
        assert!(!starts.contains(&again[2].as_ptr()));
        drop(kept);
    }

    /// Spares stay resident up to the budget, newest first; the older, and one
    /// larger than the budget by itself, are advised `MADV_FREE`, and a reused
    /// advised spare holds its values or zeros. (The mappings are not written, so
    /// they take no memory.)
    #[cfg(all(target_os = "linux", target_arch = "x86_64", not(miri)))]
    #[test]
    fn spares_beyond_the_resident_budget_are_advised_free() {
        let _turn = SPARES_IN_USE.lock().unwrap_or_else(|e| e.into_inner());
        map::clear();
        let big = map::RESIDENT_SPARE_BYTES / 8 * 3 / 4;
        drop(OutputBuffer::zeroed(big));
        assert_eq!(map::lazy(), [false]);
        drop(OutputBuffer::zeroed(big));
        assert_eq!(map::lazy(), [true, false], "the older is beyond the budget");
        drop(OutputBuffer::zeroed(map::RESIDENT_SPARE_BYTES / 8 + 1));
        assert_eq!(map::lazy(), [true, true], "beyond the budget by itself");
        map::clear();
        let mut a = OutputBuffer::zeroed(big);
        for (i, v) in a.iter_mut().enumerate().step_by(4096) {
            *v = i as f64 + 0.5;
        }
        drop(a);
        drop(OutputBuffer::zeroed(big));
        assert_eq!(map::lazy(), [true, false]);
        let newest = OutputBuffer::recycled(big).unwrap();
        assert_eq!(map::lazy(), [true]);
        let b = OutputBuffer::recycled(big).unwrap();
        assert_eq!(map::lazy(), [], "both handed out");
        drop(newest);
        for (i, &v) in b.iter().enumerate().step_by(4096) {
            assert!(v == i as f64 + 0.5 || v.to_bits() == 0, "value {i}: {v}");
        }
        map::clear();
    }
}
