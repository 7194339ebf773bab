"""What a user does with the models and real hardware (notes §2, §3, §4, §9 A2).

- Motor identification: :func:`identify_motor` fits k1, k2 (and a constant bias) of
  eq. (8) to a logged ``(time, voltage, speed)`` record by output-error least squares
  on the exact discretised model, uneven sampling allowed; :func:`fit_step_response`
  fits a step response alone. Both return a :class:`MotorFit` with standard errors.
- Speed-map calibration: :func:`calibrate_speed_map` builds the UAV emulator's
  ``f(d)`` from measured ``(duty, speed)`` pairs, dead band and saturation included
  (:class:`SpeedCalibration`).
- Energy: :func:`wheel_power`, :func:`pwm_wheel_power`, :func:`wheel_energy`,
  :func:`trajectory_energy` (a :class:`TrajectoryEnergy`, whose ``compare`` sets the
  notes' battery figure beside the motors' draw) and :func:`battery_life`.
- PWM check: :func:`compare_pwm`, :func:`check_pwm` (a :class:`PwmCheck`) and
  :func:`largest_switching_period`.
- Wheel calibration: :func:`calibrate_wheels` fits unequal wheel radii and the
  track to straight runs and in-place spins (a :class:`WheelFit`).

The work runs in Rust with the GIL released; the result classes are read-only. The
functions are also available at the top level (``diffdrive.identify_motor``, ...).
"""

from ._diffdrive import (
    BatteryLife,
    battery_life,
    calibrate_speed_map,
    check_pwm,
    compare_pwm,
    DeadBand,
    EnergyComparison,
    Estimate,
    fit_step_response,
    identify_motor,
    largest_switching_period,
    MotorFit,
    pwm_wheel_power,
    PwmCheck,
    PwmComparison,
    SpeedCalibration,
    SpeedSaturation,
    trajectory_energy,
    TrajectoryEnergy,
    wheel_energy,
    wheel_power,
    WheelEnergy,
    WheelPower,
)

__all__ = [
    "BatteryLife",
    "battery_life",
    "calibrate_speed_map",
    "check_pwm",
    "compare_pwm",
    "DeadBand",
    "EnergyComparison",
    "Estimate",
    "fit_step_response",
    "identify_motor",
    "largest_switching_period",
    "MotorFit",
    "pwm_wheel_power",
    "PwmCheck",
    "PwmComparison",
    "SpeedCalibration",
    "SpeedSaturation",
    "trajectory_energy",
    "TrajectoryEnergy",
    "wheel_energy",
    "wheel_power",
    "WheelEnergy",
    "WheelPower",
]

# Wheel calibration from UMBmark-style runs.
from ._diffdrive import calibrate_wheels, WheelFit  # noqa: E402

__all__ += ["calibrate_wheels", "WheelFit"]
