"""Does the switched PWM signal drive the motor like its average (notes §3)? The
error and ripple for a few switching periods, and the largest one within a bound.

    python examples/pwm_check.py
"""

import diffdrive as dd

base = dd.DcMotor.illustrative_soccer()
motor = dd.DcMotor(
    resistance=base.resistance, torque_constant=base.torque_constant,
    speed_constant=base.speed_constant, gear_ratio=base.gear_ratio,
    rotor_inertia=base.rotor_inertia, load_inertia=base.load_inertia,
    viscous_friction=2e-3,  # a little friction, so the steady state keeps a ripple
)
drive = dd.PwmMotor(motor=motor, supply_voltage=6.0)
command_period = 0.02
duties = [60.0] * 12 + [-20.0] * 8

for pulses in (2, 8, 32):
    waveform = dd.SwitchedPwm(command_period=command_period, switching_period=command_period / pulses)
    check = dd.check_pwm(drive, waveform, 0.0, duties)
    print(f"T2 = {1e3 * check.switching_period:7.3f} ms: max error {check.max_error:.4f} rad/s, "
          f"steady ripple {check.steady_ripple:.4f} rad/s")
best = dd.largest_switching_period(drive, command_period, 0.0, duties, error_bound=0.05)
print(f"largest T2 with error <= 0.05 rad/s: {1e3 * best.switching_period:.4f} ms "
      f"(error {best.max_error:.4f})")
