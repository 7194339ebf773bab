"""Type-checked use of the public API (`mypy --strict` runs on this file in
`make test`); it is also executed by test_typing_usage.py, so it must run."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

import diffdrive


def build() -> tuple[diffdrive.CoupledDrive, diffdrive.HandTracker]:
    chassis = diffdrive.Chassis(mass=1.5, yaw_inertia=0.004, wheel_radius=0.03, half_track=0.06)
    wheel = diffdrive.WheelDrive(effective_inertia=2e-5, voltage_gain=0.3, damping=0.02)
    drive = diffdrive.CoupledDrive(chassis=chassis, right=wheel, left=wheel)
    reference = diffdrive.CircleReference(center=(0.0, 0.0), radius=1.0, angular_rate=0.5, robots=4)
    tracker = diffdrive.HandTracker(hand=diffdrive.HandPoint(offset=0.1), gain=2.0, reference=reference)
    return drive, tracker


def single_steps() -> float:
    unicycle = diffdrive.Unicycle()
    x: tuple[float, float, float] = unicycle.step((0.0, 0.0, 0.0), (1.0, 0.5), 0.01)
    x = unicycle.step(x, (1.0, 0.5), 0.01, method="exact")
    dx = unicycle.derivative(np.zeros(3), [1.0, 0.0])
    drive, tracker = build()
    s5 = drive.step((0.0, 0.0, 0.0, 0.0, 0.0), (6.0, 6.0), 0.001)
    v, w = tracker.control(0, 0.0, x)
    return x[0] + dx[2] + s5[3] + v + w + float(drive.mass_matrix[0, 0])


def elementwise() -> NDArray[np.float64]:
    hand = diffdrive.HandPoint(offset=0.1)
    zx, zy = hand.position(1.0, 2.0, 0.3)
    total: float = zx + zy
    ax, ay = hand.position(np.zeros(4), np.ones(4), np.linspace(0, 1, 4))
    return ax + ay + total


def batched() -> NDArray[np.float64]:
    drive, tracker = build()
    x0 = np.zeros((8, 5))
    control = np.full((1, 100, 2), 6.0)
    trajectory: NDArray[np.float64] = diffdrive.rollout(drive, x0, control, 0.001)
    out = np.empty((8, 5))
    final = diffdrive.rollout([drive] * 8, x0, control, 0.001, final_only=True, out=out)
    closed = diffdrive.rollout_closed_loop(
        diffdrive.Unicycle(), tracker, np.zeros(3), 50, 0.01, robots=4, final_only=True
    )
    total = trajectory[:, -1, :2].sum(axis=1) + final[:, 0] + closed[:, 0].sum()
    return np.asarray(total, dtype=np.float64)


def families() -> float:
    motor = diffdrive.DcMotor.illustrative_soccer()
    omega: float = motor.step_response(voltage=6.0, time=0.1)
    curve = motor.step_response(voltage=6.0, time=np.linspace(0.0, 1.0, 5), initial_speed=1.0)
    driver = diffdrive.PwmDriver.for_motor(motor, supply_voltage=6.0)
    duty, saturated = driver.duty_cycle(3.0, omega)
    duties, flags = driver.duty_cycle(np.array([3.0, 9.0]), 1.0)
    counted, counted_flags, report = driver.duty_cycles(np.array([3.0, 9.0]), 1.0)
    first: int | None = report.first_saturated
    n_saturated: int = report.saturated
    current_motor: diffdrive.CurrentDrivenMotor = motor.current_driven()
    ramp: float = diffdrive.CurrentDrivenMotor(current_gain=400.0).step_response(current=0.2, time=0.1)
    ramps = current_motor.step_response(current=0.2, time=np.linspace(0.0, 1.0, 5), initial_speed=1.0)
    battery = diffdrive.Battery(voltage=5.0, capacity_amp_hours=1.5)
    loss = diffdrive.RollingResistance(rolling_resistance=0.5, mass=2.0, gravity=9.8)
    hours: float = battery.life_hours(loss.power(0.3))
    a, b = diffdrive.Unicycle().linearize((0.0, 0.0, 0.1), (1.0, 0.0))
    ok: bool = diffdrive.is_controllable(a, b)
    pwm = diffdrive.PwmMotor(motor=motor, supply_voltage=6.0)
    response = diffdrive.SwitchedPwm(command_period=0.01, switching_period=0.001).switched_response(pwm, 0.0, [50.0])
    solution = diffdrive.DormandPrince(rtol=1e-8, atol=1e-10).integrate(motor, (0.0,), (6.0,), 0.0, 0.1)
    trajectory = diffdrive.rollout(motor, [0.0], [[[6.0]]], 0.01, steps=10, method="exact")
    return (
        omega + float(curve[-1]) + duty + float(saturated) + float(duties[0]) + float(flags.sum())
        + hours + float(ok) + float(response[-1]) + float(solution["state"][0]) + float(trajectory[0, -1, 0])
        + float(counted[0]) + float(counted_flags.sum()) + (first or 0) + n_saturated + ramp
        + float(ramps[-1])
    )


def user_code() -> float:
    """A user's controller and model, as the README writes them; the tuple result of
    ``return_controls=True`` is typed as such."""
    import numpy as np

    def steer(t: float, x: "np.ndarray") -> "np.ndarray":
        return np.stack([np.full(len(x), 0.5), -np.sin(x[:, 2])], axis=1)

    states, applied = diffdrive.rollout_closed_loop(
        diffdrive.Unicycle(), steer, np.zeros((2, 3)), 10, 0.01, control_period=2, return_controls=True
    )
    model = diffdrive.Model(lambda x, u: np.concatenate([u, x[:, :1]], axis=1), 3, 2)
    path = diffdrive.rollout(model, np.zeros(3), np.ones((5, 2)), 0.1)
    a, b = model.linearize([0.0, 0.0, 0.0], [1.0, 0.0])
    names: tuple[str, ...] = diffdrive.Unicycle().state_names
    return float(states[0, -1, 0] + applied[0, 0, 0] + path[-1, 0] + a[0, 0] + b[0, 0]) + len(names)


def errors() -> str:
    try:
        diffdrive.Chassis(mass=float("nan"), yaw_inertia=1.0, wheel_radius=1.0, half_track=1.0)
    except diffdrive.ParameterError as error:
        return str(error)
    return ""


if __name__ == "__main__":
    print(single_steps(), elementwise(), batched(), families(), user_code(), errors())
