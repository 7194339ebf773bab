"""Identify a motor's k1 and k2 (notes §2, eq. (8)) from a noisy, unevenly sampled
log, and calibrate a speed map f(d) with a dead band and saturation (notes §9 A2).

    python examples/identify_motor.py
"""

import numpy as np

import diffdrive as dd

# The "hardware": the illustrative soccer motor, logged every 1-2 ms with noise.
truth = dd.DcMotor.illustrative_soccer().first_order()
rng = np.random.default_rng(1)
dts = 0.001 + 0.001 * rng.random(499)
times = np.concatenate([[0.0], np.cumsum(dts)])
voltages = np.where((np.arange(500) // 60) % 2 == 0, 5.0, -2.0)
speeds = np.zeros(500)
for k in range(499):
    speeds[k + 1] = truth.step((speeds[k],), (voltages[k],), dts[k], method="exact")[0]
speeds += rng.normal(0.0, 0.05, 500)

fit = dd.identify_motor(times, voltages, speeds)
print(f"motor identification from {fit.samples} samples")
print(f"  k1 = {fit.k1.value:8.3f} ± {fit.k1.standard_error:.3f} rad/s²/V (true {truth.k1:.3f})")
print(f"  k2 = {fit.k2.value:8.3f} ± {fit.k2.standard_error:.3f} 1/s      (true {truth.k2:.3f})")
print(f"  residual {fit.residual_rms:.4f} rad/s")

# A measured f(d): dead band below 8 %, saturation above 85 %.
duties = np.linspace(-100.0, 100.0, 41)
measured = 0.35 * np.clip(np.abs(duties) - 8.0, 0.0, 77.0) * np.sign(duties)
calibration = dd.calibrate_speed_map(duties, measured, speed_tolerance=0.01)
print(f"speed map: dead band {calibration.dead_band}, saturation {calibration.positive_saturation}")
print(f"  duty for 10 rad/s: {calibration.speed_map.duty_strict(10.0):.2f} %")
