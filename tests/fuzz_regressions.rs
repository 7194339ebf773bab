//! Replays the fuzz targets' properties (issue 6, item 1) in `cargo test`: every input
//! kept under `fuzz/regressions/<target>/` (inputs the fuzzer once found failing, kept
//! after the fix), and a fixed set of pseudo-random byte strings so the shared checks
//! stay exercised even where no regression has been recorded yet.

#[path = "../fuzz/src/checks.rs"]
mod checks;

use std::path::Path;

type Check = fn(&[u8]);

const TARGETS: [(&str, Check); 5] = [
    ("fuzz_motor_pwm", checks::check_motor_pwm),
    ("fuzz_chassis", checks::check_chassis),
    ("fuzz_kinematics_hand", checks::check_kinematics_hand),
    ("fuzz_uav", checks::check_uav),
    ("fuzz_rollout", checks::check_rollout),
];

#[test]
fn recorded_fuzz_inputs_pass() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/regressions");
    let mut replayed = 0;
    for (target, check) in TARGETS {
        let Ok(dir) = std::fs::read_dir(root.join(target)) else {
            continue;
        };
        let mut files: Vec<_> = dir.filter_map(|e| e.ok().map(|e| e.path())).collect();
        files.sort();
        for file in files.iter().filter(|f| f.is_file()) {
            let data = std::fs::read(file).expect("readable regression input");
            println!("{target}: {}", file.display());
            check(&data);
            replayed += 1;
        }
    }
    println!("replayed {replayed} recorded inputs");
}

#[test]
fn pseudo_random_inputs_pass() {
    // A fixed xorshift stream: deterministic, and unlike the fuzzer's corpus it needs
    // no files.
    let mut state: u64 = 0x9e37_79b9_7f4a_7c15;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    for (_, check) in TARGETS {
        for _ in 0..300 {
            let len = (next() % 256) as usize;
            let data: Vec<u8> = (0..len).map(|_| next() as u8).collect();
            check(&data);
        }
        check(&[]);
    }
}
