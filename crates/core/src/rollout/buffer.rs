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
/// Large buffers on Linux x86-64 are anonymous memory mappings starting on a 2 MiB
/// boundary and advised for transparent huge pages; everything else (small buffers,
/// other systems, or a mapping the OS refuses) is a `Vec<f64>` from the allocator's
/// zeroed memory. Either way the pages are first touched by whoever writes them, so a
/// rollout's threads fault them in parallel.
pub struct OutputBuffer {
    storage: Storage,
}

enum Storage {
    Heap(Vec<f64>),
    #[cfg(all(target_os = "linux", target_arch = "x86_64", not(miri)))]
    Mapped(map::Mapping),
}

impl OutputBuffer {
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
    pub fn into_vec(self) -> Vec<f64> {
        match self.storage {
            Storage::Heap(v) => v,
            #[cfg(all(target_os = "linux", target_arch = "x86_64", not(miri)))]
            Storage::Mapped(m) => m.as_slice().to_vec(),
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
    use memmap2::{Advice, MmapMut, MmapOptions};

    /// The transparent huge page size of x86-64.
    const HUGE_PAGE: usize = 2 << 20;

    /// An anonymous private mapping holding `len` `f64` from a 2 MiB boundary, owned.
    pub(super) struct Mapping {
        /// The whole reservation: the buffer plus up to 2 MiB before it, to align it.
        /// The bytes outside the buffer are never touched, so they take no memory.
        map: MmapMut,
        /// Byte offset of the buffer in `map`: `map.as_ptr() + offset` is a multiple
        /// of 2 MiB.
        offset: usize,
        len: usize,
    }

    impl Mapping {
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
            Some(Self { map, offset, len })
        }

        pub(super) fn as_slice(&self) -> &[f64] {
            let bytes = &self.map[self.offset..self.offset + 8 * self.len];
            // SAFETY: `bytes` is a borrow of `8 * len` bytes of the mapping owned by
            // `self` (the range is in bounds: `zeroed` reserved `offset + 8 len`
            // bytes and more, and the index above checks it), starting on a 2 MiB
            // (so 8-byte) boundary; every bit pattern is a valid `f64`, and the
            // kernel zero-filled the pages (0.0). The slice borrows `self`.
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

    #[test]
    fn buffers_are_zero_and_writable_at_every_size() {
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
        let b = OutputBuffer::zeroed(MAP_FROM_BYTES / 8);
        assert!(b.is_mapped());
        assert_eq!(b.as_ptr() as usize % (2 << 20), 0);
        assert!(!OutputBuffer::zeroed(1000).is_mapped());
    }
}
