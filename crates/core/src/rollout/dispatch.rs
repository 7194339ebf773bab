//! The instruction set the rollout engine compiles its block loop for, chosen at run
//! time for the CPU (no `-C target-cpu` needed).
//!
//! A [`Level`] can only be obtained from run-time detection ([`Level::detect`], and
//! `Level::available` in the tests), which checks every feature the corresponding loop is
//! compiled with; the engine's safe entry therefore cannot be handed a level the CPU
//! lacks.
//!
//! Which loops exist is decided at build time (build.rs): the baseline always, and
//! on x86-64 an AVX2 and an AVX-512 loop unless the build target already guarantees
//! their features (then the baseline is that level's code, and the level is the
//! build's *floor*: the environment cannot lower it further), and the AVX-512 loop
//! unless `--cfg diffdrive_no_avx512` is given (then no level is detected above
//! AVX2).

use std::sync::OnceLock;

/// The instruction sets the engine's block loop is compiled for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Isa {
    /// AVX-512F/DQ with AVX2 and FMA, 8 lanes of f64 per register.
    Avx512,
    /// AVX2 and FMA, 4 lanes per register.
    Avx2,
    /// Whatever the build target allows (SSE2 on generic x86-64).
    Portable,
}

/// A detected instruction set (see the module docs). The block loop never uses fused
/// multiply-adds, so every level computes the same bits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Level(Isa);

/// The features the AVX-512 block loop is compiled with (`#[target_feature]` in
/// `engine.rs`; keep the two lists equal). [`Level::best`] checks each of them.
#[cfg_attr(not(avx512_kernel), allow(dead_code))]
pub(crate) const AVX512_FEATURES: [&str; 4] = ["avx512f", "avx512dq", "avx2", "fma"];
/// The features the AVX2 block loop is compiled with.
#[cfg_attr(not(avx2_kernel), allow(dead_code))]
pub(crate) const AVX2_FEATURES: [&str; 2] = ["avx2", "fma"];

impl Level {
    /// The best level this CPU supports, lowered by the environment variable
    /// `DIFFDRIVE_SIMD` = `avx512`, `avx2` or `portable` when set (a level the CPU
    /// lacks is not taken; an unknown value is reported once on standard error and
    /// ignored). Detected once per process.
    pub(crate) fn detect() -> Self {
        static LEVEL: OnceLock<Level> = OnceLock::new();
        *LEVEL.get_or_init(|| {
            let best = Self::best();
            let wanted = std::env::var("DIFFDRIVE_SIMD").ok();
            match choose(best, floor(), wanted.as_deref()) {
                Ok(level) => level,
                Err(message) => {
                    eprintln!("diffdrive: {message}");
                    best
                }
            }
        })
    }

    /// The best compiled-in level whose every feature this CPU has.
    fn best() -> Self {
        #[cfg(avx512_kernel)]
        if AVX512_FEATURES.iter().all(|f| detected(f)) {
            return Self(Isa::Avx512);
        }
        #[cfg(avx2_kernel)]
        if AVX2_FEATURES.iter().all(|f| detected(f)) {
            return Self(Isa::Avx2);
        }
        Self(floor())
    }

    /// Every level this build can run on this CPU, best first, down to the floor (for
    /// tests that compare them).
    #[cfg(test)]
    pub(crate) fn available() -> Vec<Self> {
        let (best, floor) = (rank(Self::best().0), rank(floor()));
        [Isa::Avx512, Isa::Avx2, Isa::Portable]
            .into_iter()
            .filter(|&isa| (floor..=best).contains(&rank(isa)))
            .map(Self)
            .collect()
    }

    /// The level's name: `"avx512f"`, `"avx2"` or `"portable"`.
    pub(crate) fn name(self) -> &'static str {
        match self.0 {
            Isa::Avx512 => "avx512f",
            Isa::Avx2 => "avx2",
            Isa::Portable => "portable",
        }
    }

    /// Whether this is the AVX-512 level.
    #[cfg_attr(not(avx512_kernel), allow(dead_code))]
    pub(crate) fn is_avx512(self) -> bool {
        self.0 == Isa::Avx512
    }

    /// Whether this is the AVX2 level.
    #[cfg_attr(not(avx2_kernel), allow(dead_code))]
    pub(crate) fn is_avx2(self) -> bool {
        self.0 == Isa::Avx2
    }
}

/// The level the build target itself guarantees: the baseline loop's.
fn floor() -> Isa {
    if cfg!(target_has_avx512) {
        Isa::Avx512
    } else if cfg!(target_has_avx2) {
        Isa::Avx2
    } else {
        Isa::Portable
    }
}

/// The order of the levels, lowest 0.
fn rank(isa: Isa) -> u8 {
    match isa {
        Isa::Avx512 => 2,
        Isa::Avx2 => 1,
        Isa::Portable => 0,
    }
}

/// Whether the CPU has the x86 feature `name` (one of the names above).
#[cfg(target_arch = "x86_64")]
#[cfg_attr(not(any(avx512_kernel, avx2_kernel)), allow(dead_code))]
fn detected(name: &str) -> bool {
    use std::arch::is_x86_feature_detected as has;
    match name {
        "avx512f" => has!("avx512f"),
        "avx512dq" => has!("avx512dq"),
        "avx2" => has!("avx2"),
        "fma" => has!("fma"),
        _ => false,
    }
}

/// The level `DIFFDRIVE_SIMD=wanted` asks for, given the CPU's `best` and the
/// build's `floor`; an error message for a value that is unknown, names a level the
/// CPU lacks or one below the floor.
fn choose(best: Level, floor: Isa, wanted: Option<&str>) -> Result<Level, String> {
    let isa = match wanted.map(str::trim) {
        None | Some("") => return Ok(best),
        Some("avx512" | "avx512f") => Isa::Avx512,
        Some("avx2") => Isa::Avx2,
        Some("portable") => Isa::Portable,
        Some(other) => {
            return Err(format!(
                "DIFFDRIVE_SIMD={other:?} is not one of avx512, avx2, portable; using {}",
                best.name()
            ));
        }
    };
    if rank(isa) > rank(best.0) {
        return Err(format!(
            "DIFFDRIVE_SIMD asks for {} but this CPU supports at most {}; using {}",
            Level(isa).name(),
            best.name(),
            best.name()
        ));
    }
    if rank(isa) < rank(floor) {
        return Err(format!(
            "DIFFDRIVE_SIMD asks for {} but this build's baseline already is {} (its \
             target CPU has the features); using {}",
            Level(isa).name(),
            Level(floor).name(),
            best.name()
        ));
    }
    Ok(Level(isa))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_environment_can_lower_the_level_but_not_raise_it() {
        let portable = Level(Isa::Portable);
        let avx2 = Level(Isa::Avx2);
        let floor = Isa::Portable;
        assert_eq!(choose(avx2, floor, None), Ok(avx2));
        assert_eq!(choose(avx2, floor, Some("portable")), Ok(portable));
        assert_eq!(choose(avx2, floor, Some(" avx2 ")), Ok(avx2));
        let refused = choose(avx2, floor, Some("avx512")).unwrap_err();
        assert!(refused.contains("at most avx2"), "{refused}");
        assert!(choose(portable, floor, Some("avx2")).is_err());
        let unknown = choose(avx2, floor, Some("sse9")).unwrap_err();
        assert!(
            unknown.contains("\"sse9\"") && unknown.contains("using avx2"),
            "{unknown}"
        );
    }

    #[test]
    fn the_environment_cannot_lower_the_level_below_the_builds_baseline() {
        // A build for a target CPU with AVX2 has no portable loop of its own.
        let avx512 = Level(Isa::Avx512);
        let avx2 = Level(Isa::Avx2);
        assert_eq!(choose(avx512, Isa::Avx2, Some("avx2")), Ok(avx2));
        let refused = choose(avx512, Isa::Avx2, Some("portable")).unwrap_err();
        assert!(
            refused.contains("baseline already is avx2") && refused.contains("using avx512f"),
            "{refused}"
        );
        assert_eq!(choose(avx2, Isa::Avx2, None), Ok(avx2));
    }

    #[test]
    fn every_available_level_is_supported_by_this_cpu() {
        let all = Level::available();
        assert_eq!(all[0], Level::best());
        assert_eq!(*all.last().unwrap(), Level(floor()));
        #[cfg(target_arch = "x86_64")]
        for level in all {
            if level.is_avx512() {
                assert!(AVX512_FEATURES.iter().all(|f| detected(f)));
            }
            if level.is_avx2() {
                assert!(AVX2_FEATURES.iter().all(|f| detected(f)));
            }
        }
    }
}
