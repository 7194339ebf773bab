//! Which instruction-set kernels the rollout engine compiles (`on_level` in
//! src/rollout/engine.rs, `Level` in src/rollout/dispatch.rs).
//!
//! On x86-64 the block loop is compiled for AVX-512 and for AVX2 besides the
//! baseline, and the best one the CPU has is picked at run time. A level whose
//! features the build target already guarantees (`-C target-cpu=native`,
//! `-C target-cpu=x86-64-v3`, ...) is not compiled again: the baseline kernel is
//! then that level's code. `--cfg diffdrive_no_avx512` leaves the AVX-512 kernel out
//! (a third less code to compile, for machines that lack AVX-512).

fn main() {
    println!("cargo::rustc-check-cfg=cfg(diffdrive_no_avx512)");
    cfg_aliases::cfg_aliases! {
        // The build target guarantees every feature of the AVX-512 (AVX2) kernel.
        target_has_avx512: { all(target_feature = "avx512f", target_feature = "avx512dq",
            target_feature = "avx2", target_feature = "fma") },
        target_has_avx2: { all(target_feature = "avx2", target_feature = "fma") },
        // The kernels compiled besides the baseline.
        avx512_kernel: { all(target_arch = "x86_64", not(diffdrive_no_avx512),
            not(target_has_avx512)) },
        avx2_kernel: { all(target_arch = "x86_64", not(target_has_avx2)) },
        // The register lane types (crates/core/src/lanes/): where a kernel, or the
        // baseline, runs with their features.
        zmm_lanes: { any(avx512_kernel, all(target_arch = "x86_64", target_has_avx512)) },
        ymm_lanes: { any(avx2_kernel, all(target_arch = "x86_64", target_has_avx2,
            not(target_has_avx512))) },
    }
}
