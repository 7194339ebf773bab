//! Lane-parallel math on `[f64; L]` blocks, written so LLVM vectorises it for the
//! instruction set of the function it is inlined into, and the run-time choice of
//! that instruction set.

/// The instruction set a fast kernel is compiled for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Level {
    /// AVX-512F/DQ, 8 lanes of f64 per register.
    Avx512,
    /// AVX2 + FMA, 4 lanes per register.
    Avx2,
    /// Whatever the build target allows (SSE2 on generic x86-64).
    Portable,
}

impl Level {
    /// The best level this CPU supports.
    pub(crate) fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f")
                && std::arch::is_x86_feature_detected!("avx512dq")
            {
                return Self::Avx512;
            }
            if std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
            {
                return Self::Avx2;
            }
        }
        Self::Portable
    }

    pub(crate) fn name(self) -> &'static str {
        match self {
            Self::Avx512 => "avx512f",
            Self::Avx2 => "avx2",
            Self::Portable => "portable",
        }
    }
}
