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
    not(all(target_os = "linux", target_arch = "x86_64")),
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
    #[cfg(all(target_os = "linux", target_arch = "x86_64"))]
    Mapped(map::Mapping),
}

impl OutputBuffer {
    /// `len` zeros.
    pub(crate) fn zeroed(len: usize) -> Self {
        #[cfg(all(target_os = "linux", target_arch = "x86_64"))]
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
            #[cfg(all(target_os = "linux", target_arch = "x86_64"))]
            Storage::Mapped(_) => true,
        }
    }

    /// The values as a `Vec<f64>` (a copy when the buffer is mapped).
    pub fn into_vec(self) -> Vec<f64> {
        match self.storage {
            Storage::Heap(v) => v,
            #[cfg(all(target_os = "linux", target_arch = "x86_64"))]
            Storage::Mapped(m) => m.as_slice().to_vec(),
        }
    }
}

impl Deref for OutputBuffer {
    type Target = [f64];
    fn deref(&self) -> &[f64] {
        match &self.storage {
            Storage::Heap(v) => v,
            #[cfg(all(target_os = "linux", target_arch = "x86_64"))]
            Storage::Mapped(m) => m.as_slice(),
        }
    }
}

impl DerefMut for OutputBuffer {
    fn deref_mut(&mut self) -> &mut [f64] {
        match &mut self.storage {
            Storage::Heap(v) => v,
            #[cfg(all(target_os = "linux", target_arch = "x86_64"))]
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

#[cfg(all(target_os = "linux", target_arch = "x86_64"))]
mod map {
    use std::ffi::{c_int, c_void};
    use std::ptr::NonNull;

    // The Linux x86-64 ABI values (asm-generic/mman-common.h).
    const PROT_READ: c_int = 0x1;
    const PROT_WRITE: c_int = 0x2;
    const MAP_PRIVATE: c_int = 0x02;
    const MAP_ANONYMOUS: c_int = 0x20;
    const MADV_HUGEPAGE: c_int = 14;
    const MAP_FAILED: *mut c_void = !0usize as *mut c_void;

    /// The base and the transparent huge page sizes of x86-64.
    const PAGE: usize = 4 << 10;
    const HUGE_PAGE: usize = 2 << 20;

    unsafe extern "C" {
        fn mmap(
            addr: *mut c_void,
            len: usize,
            prot: c_int,
            flags: c_int,
            fd: c_int,
            offset: i64,
        ) -> *mut c_void;
        fn munmap(addr: *mut c_void, len: usize) -> c_int;
        fn madvise(addr: *mut c_void, len: usize, advice: c_int) -> c_int;
    }

    /// An anonymous private mapping of `len` `f64`, 2 MiB aligned, owned.
    pub(super) struct Mapping {
        ptr: NonNull<f64>,
        len: usize,
        /// Mapped bytes (from `ptr`), a whole number of pages.
        bytes: usize,
    }

    // SAFETY: the mapping is owned memory reached only through this value (as a
    // `Vec<f64>` is), so moving it to or sharing `&` of it between threads is fine.
    unsafe impl Send for Mapping {}
    // SAFETY: as above; `&Mapping` only gives `&[f64]`.
    unsafe impl Sync for Mapping {}

    impl Mapping {
        /// `len ≥ 1` zeros, or `None` when the OS refuses the mapping.
        pub(super) fn zeroed(len: usize) -> Option<Self> {
            // Whole base pages: a partial huge page at the end stays on base pages, so
            // the resident size never exceeds the output by more than 4 KiB.
            let bytes = len.checked_mul(8)?.checked_next_multiple_of(PAGE)?;
            let reserve = bytes.checked_add(HUGE_PAGE)?;
            // SAFETY: a fresh anonymous mapping (no address hint, no file) aliases no
            // Rust memory; the result is checked against MAP_FAILED.
            let raw = unsafe {
                mmap(
                    std::ptr::null_mut(),
                    reserve,
                    PROT_READ | PROT_WRITE,
                    MAP_PRIVATE | MAP_ANONYMOUS,
                    -1,
                    0,
                )
            };
            if raw == MAP_FAILED || raw.is_null() {
                return None;
            }
            // Trim the reservation to a range starting on a 2 MiB boundary, so that every
            // whole 2 MiB of the buffer can be a huge page.
            let start = raw as usize;
            let head = start.next_multiple_of(HUGE_PAGE) - start;
            let tail = reserve - head - bytes;
            // SAFETY: both ranges lie inside the mapping just made, page aligned (mmap
            // returns page-aligned memory; `head`, `bytes` are multiples of 4 KiB),
            // and nothing refers to them. A failed unmap only leaks address space.
            unsafe {
                if head > 0 {
                    munmap(raw, head);
                }
                if tail > 0 {
                    munmap(raw.cast::<u8>().add(head + bytes).cast(), tail);
                }
            }
            // SAFETY: `start + head` is inside the mapping, hence non-null.
            let ptr = unsafe { raw.cast::<u8>().add(head) };
            // SAFETY: advice on our own mapping; a refusal (huge pages disabled) leaves
            // ordinary pages, which is fine.
            unsafe { madvise(ptr.cast(), bytes, MADV_HUGEPAGE) };
            Some(Self {
                ptr: NonNull::new(ptr.cast::<f64>())?,
                len,
                bytes,
            })
        }

        pub(super) fn as_slice(&self) -> &[f64] {
            // SAFETY: `ptr` is 2 MiB (so 8-byte) aligned, points to `bytes ≥ 8 len`
            // readable bytes owned by `self`, zero-filled by the kernel (all-zero bits
            // are the f64 0.0) or written since as f64.
            unsafe { std::slice::from_raw_parts(self.ptr.as_ptr(), self.len) }
        }

        pub(super) fn as_mut_slice(&mut self) -> &mut [f64] {
            // SAFETY: as in `as_slice`, and `&mut self` makes the borrow unique.
            unsafe { std::slice::from_raw_parts_mut(self.ptr.as_ptr(), self.len) }
        }
    }

    impl Drop for Mapping {
        fn drop(&mut self) {
            // SAFETY: the range is exactly what `zeroed` kept mapped, and no borrow of
            // it outlives `self`.
            unsafe { munmap(self.ptr.as_ptr().cast(), self.bytes) };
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

    #[cfg(all(target_os = "linux", target_arch = "x86_64"))]
    #[test]
    fn large_buffers_are_huge_page_aligned_mappings() {
        let b = OutputBuffer::zeroed(MAP_FROM_BYTES / 8);
        assert!(b.is_mapped());
        assert_eq!(b.as_ptr() as usize % (2 << 20), 0);
        assert!(!OutputBuffer::zeroed(1000).is_mapped());
    }
}
