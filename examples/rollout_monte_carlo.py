"""Monte Carlo over model constants: 1000 robots whose motors' gains differ by ±5 %,
all driven by the same voltages, rolled out at once in Rust (notes §4 dynamics).
How far apart do they end up?

    python examples/rollout_monte_carlo.py
"""

import numpy as np

import diffdrive as dd

rng = np.random.default_rng(0)
motor = dd.DcMotor.illustrative_soccer()
nominal = dd.WheelDrive.from_motor(
    motor, hub_and_wheel_inertia=dd.WheelAssembly.illustrative_soccer().wheel_inertia_without_robot
)
chassis = dd.Chassis(mass=2.0, yaw_inertia=0.004, wheel_radius=0.03, half_track=0.06)


def wheel(scale: float) -> dd.WheelDrive:
    return dd.WheelDrive(
        effective_inertia=nominal.effective_inertia,
        voltage_gain=scale * nominal.voltage_gain,
        damping=nominal.damping,
    )


robots = 1000
scales = 1.0 + 0.05 * rng.uniform(-1.0, 1.0, size=(robots, 2))
models = [dd.CoupledDrive(chassis=chassis, right=wheel(r), left=wheel(l)) for r, l in scales]
control = np.full((1, 2000, 2), 4.0)  # 2 s at 4 V on both wheels, 1 ms steps
final = dd.rollout(models, np.zeros(5), control, 1e-3, final_only=True)

spread = np.hypot(final[:, 0] - final[:, 0].mean(), final[:, 1] - final[:, 1].mean())
print(f"{robots} robots, 2 s straight at 4 V: mean x = {final[:, 0].mean():.3f} m")
print(f"position spread: rms {np.sqrt(np.mean(spread**2)) * 100:.1f} cm, worst {spread.max() * 100:.1f} cm")
print(f"heading spread: rms {np.degrees(final[:, 2].std()):.1f} deg")
