"""Right and left wheel radii that differ in the coupled dynamics (notes §5 with one
radius per wheel): the bindings against SciPy's ``solve_ivp`` of the body-frame
Newton–Euler equations typed in here, equal radii as the single-radius chassis,
and the parameters named and validated."""

from __future__ import annotations

import copy
import math
import pickle

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import diffdrive as dd

MASS, YAW, HALF_TRACK = 1.5, 0.004, 0.06
R_R, R_L = 0.0312, 0.0287
G = 9.81


def wheels() -> tuple[dd.WheelDrive, dd.WheelDrive]:
    return (
        dd.WheelDrive(effective_inertia=2e-5, voltage_gain=0.3, damping=0.02),
        dd.WheelDrive(effective_inertia=3.5e-5, voltage_gain=0.25, damping=0.03),
    )


def newton_euler(mu: float, voltages: tuple[float, float]):  # type: ignore[no-untyped-def]
    """The body-frame equations, state (x, y, psi, v, omega): per wheel
    ``J_e dω_w/dt = τ_w - r_w f_w`` with ``ω_w = (v ± b omega)/r_w`` and
    ``τ_w = a e - c ω_w``; the chassis ``M dv/dt = f_r + f_l - μ M g sgn(v)``,
    ``J domega/dt = b (f_r - f_l)``. Eliminating the ground forces ``f_w`` with
    ``ρ_w = J_e,w / r_w²``:

        (M + ρ_r + ρ_l) dv/dt + b (ρ_r - ρ_l) domega/dt = τ_r/r_r + τ_l/r_l - μ M g sgn(v)
        b (ρ_r - ρ_l) dv/dt + (J + b² (ρ_r + ρ_l)) domega/dt = b (τ_r/r_r - τ_l/r_l)
    """
    right, left = wheels()
    radii = (R_R, R_L)
    drives = (right, left)
    rho = [d.effective_inertia / r**2 for d, r in zip(drives, radii)]
    b = HALF_TRACK
    a11, a12, a22 = MASS + rho[0] + rho[1], b * (rho[0] - rho[1]), YAW + b * b * (rho[0] + rho[1])
    matrix = np.array([[a11, a12], [a12, a22]])

    def rhs(_t: float, s: np.ndarray) -> list[float]:
        _, _, psi, v, w = s
        speeds = ((v + b * w) / R_R, (v - b * w) / R_L)
        tau = [d.voltage_gain * e - d.damping * om for d, e, om in zip(drives, voltages, speeds)]
        force = tau[0] / R_R + tau[1] / R_L - mu * MASS * G * math.copysign(1.0, v)
        torque = b * (tau[0] / R_R - tau[1] / R_L)
        vd, wd = np.linalg.solve(matrix, [force, torque])
        return [v * math.cos(psi), v * math.sin(psi), w, vd, wd]

    return rhs


@pytest.mark.parametrize("mu", [0.0, 0.05])
def test_unequal_radii_match_solve_ivp_of_the_newton_euler_equations(mu: float) -> None:
    chassis = dd.Chassis(mass=MASS, yaw_inertia=YAW, right_radius=R_R, left_radius=R_L, half_track=HALF_TRACK)
    right, left = wheels()
    drive = dd.CoupledDrive(chassis=chassis, right=right, left=left, rolling_resistance=mu, gravity=G)
    voltages = (5.0, 3.5)
    x0 = np.array([0.2, -0.1, 0.3, 20.0, 14.0])
    v0, w0 = drive.body_velocity(x0)
    assert v0 == pytest.approx((R_R * 20.0 + R_L * 14.0) / 2, rel=1e-15)
    assert w0 == pytest.approx((R_R * 20.0 - R_L * 14.0) / (2 * HALF_TRACK), rel=1e-14)
    times = np.linspace(0.05, 1.0, 20)
    solver = dd.DormandPrince(rtol=1e-13, atol=1e-15)
    got = solver.integrate_to_times(drive, x0, voltages, 0.0, times)
    reference = solve_ivp(
        newton_euler(mu, voltages),
        (0.0, 1.0),
        [x0[0], x0[1], x0[2], v0, w0],
        method="DOP853",
        t_eval=times,
        rtol=1e-13,
        atol=1e-15,
    )
    assert reference.success
    ref = reference.y.T
    assert np.all(ref[:, 3] > 0), "forward throughout: sgn(v) = 1"
    np.testing.assert_allclose(got[:, :3], ref[:, :3], rtol=1e-10, atol=1e-12)
    body = np.array([drive.body_velocity(x) for x in got])
    np.testing.assert_allclose(body, ref[:, 3:], rtol=1e-10, atol=1e-12)
    # The wheel speeds themselves, from the reference's (v, omega).
    speeds = np.column_stack(
        [(ref[:, 3] + HALF_TRACK * ref[:, 4]) / R_R, (ref[:, 3] - HALF_TRACK * ref[:, 4]) / R_L]
    )
    np.testing.assert_allclose(got[:, 3:], speeds, rtol=1e-10)


def test_mass_matrix_has_the_lagrangian_entries() -> None:
    chassis = dd.Chassis(mass=MASS, yaw_inertia=YAW, right_radius=R_R, left_radius=R_L, half_track=HALF_TRACK)
    right, left = wheels()
    m = dd.CoupledDrive(chassis=chassis, right=right, left=left).mass_matrix
    jb = YAW / (4 * HALF_TRACK**2)
    expected = np.array(
        [
            [2e-5 + MASS * R_R**2 / 4 + jb * R_R**2, R_R * R_L * (MASS / 4 - jb)],
            [R_R * R_L * (MASS / 4 - jb), 3.5e-5 + MASS * R_L**2 / 4 + jb * R_L**2],
        ]
    )
    np.testing.assert_allclose(m, expected, rtol=1e-15)


def test_equal_radii_are_the_single_radius_chassis_exactly() -> None:
    one = dd.Chassis(mass=MASS, yaw_inertia=YAW, wheel_radius=0.03, half_track=HALF_TRACK)
    two = dd.Chassis(mass=MASS, yaw_inertia=YAW, right_radius=0.03, left_radius=0.03, half_track=HALF_TRACK)
    calibrated = dd.Chassis.from_calibration(
        mass=MASS,
        yaw_inertia=YAW,
        calibration=dd.WheelCalibration(right_radius=0.03, left_radius=0.03, half_track=HALF_TRACK),
    )
    assert one == two == calibrated and hash(one) == hash(two)
    assert repr(two) == repr(one) and "wheel_radius=0.03" in repr(one)
    right, left = wheels()
    a = dd.CoupledDrive(chassis=one, right=right, left=left, rolling_resistance=0.2)
    b = dd.CoupledDrive(chassis=two, right=right, left=left, rolling_resistance=0.2)
    x, u = (0.1, 0.2, 0.3, 12.0, -4.0), (3.0, -2.0)
    assert a.derivative(x, u) == b.derivative(x, u)
    assert a.step(x, u, 0.01, "rk4") == b.step(x, u, 0.01, "rk4")


def test_unequal_chassis_exposes_both_radii_and_round_trips() -> None:
    chassis = dd.Chassis(mass=MASS, yaw_inertia=YAW, right_radius=R_R, left_radius=R_L, half_track=HALF_TRACK)
    assert (chassis.right_radius, chassis.left_radius) == (R_R, R_L)
    assert chassis.wheel_radius == pytest.approx((R_R + R_L) / 2, rel=1e-15)
    assert chassis.calibration == dd.WheelCalibration(right_radius=R_R, left_radius=R_L, half_track=HALF_TRACK)
    fr, fl = chassis.rim_forces(0.3, [0.1, -0.2])
    assert fr == pytest.approx(0.3 / R_R) and np.allclose(fl, np.array([0.1, -0.2]) / R_L)
    assert eval(repr(chassis), {"Chassis": dd.Chassis}) == chassis
    assert "right_radius=0.0312" in repr(chassis) and "wheel_radius" not in repr(chassis)
    assert pickle.loads(pickle.dumps(chassis)) == chassis and copy.deepcopy(chassis) == chassis
    right, left = wheels()
    drive = dd.CoupledDrive(chassis=chassis, right=right, left=left)
    assert drive.calibration == chassis.calibration
    assert pickle.loads(pickle.dumps(drive)) == drive
    # The PWM drive on the same chassis moves with both radii.
    motor = dd.DcMotor.illustrative_soccer()
    pwm = dd.PwmCoupledDrive.from_motors(
        chassis=chassis, right_motor=motor, hub_and_wheel_inertia=2e-6, supply_voltage=7.2
    )
    d = pwm.derivative((0.0, 0.0, 0.0, 30.0, 20.0), (60.0, 40.0))
    assert d[0] == pytest.approx((R_R * 30 + R_L * 20) / 2, rel=1e-14)
    assert d[2] == pytest.approx((R_R * 30 - R_L * 20) / (2 * HALF_TRACK), rel=1e-12)


@pytest.mark.parametrize(
    ("kwargs", "name", "rule"),
    [
        ({"right_radius": -0.03, "left_radius": 0.03}, "right_radius", "must be > 0"),
        ({"right_radius": 0.03, "left_radius": 0.0}, "left_radius", "must be > 0"),
        ({"right_radius": 0.03, "left_radius": math.nan}, "left_radius", "is not finite"),
        ({"right_radius": math.inf, "left_radius": 0.03}, "right_radius", "is not finite"),
        ({"right_radius": 0.03, "left_radius": 1e200}, "left_radius", "finite and > 0"),
        ({"wheel_radius": 5e-324}, "wheel_radius", "finite and > 0"),
    ],
)
def test_radii_are_validated_with_name_value_and_rule(kwargs: dict[str, float], name: str, rule: str) -> None:
    with pytest.raises(dd.ParameterError, match=rf"`{name}` = .*{rule}") as info:
        dd.Chassis(mass=MASS, yaw_inertia=YAW, half_track=HALF_TRACK, **kwargs)
    assert isinstance(info.value, ValueError)


def test_radius_keywords_must_be_one_radius_or_both() -> None:
    with pytest.raises(TypeError, match="not both"):
        dd.Chassis(mass=MASS, yaw_inertia=YAW, wheel_radius=0.03, right_radius=0.03, left_radius=0.03, half_track=HALF_TRACK)
    with pytest.raises(TypeError, match="wheel_radius"):
        dd.Chassis(mass=MASS, yaw_inertia=YAW, right_radius=0.03, half_track=HALF_TRACK)
    with pytest.raises(TypeError, match="wheel_radius"):
        dd.Chassis(mass=MASS, yaw_inertia=YAW, half_track=HALF_TRACK)
    with pytest.raises(dd.ParameterError, match="`calibration.right_radius`"):
        dd.Chassis.from_calibration(
            mass=1e10,
            yaw_inertia=YAW,
            calibration=dd.WheelCalibration(right_radius=1e150, left_radius=0.03, half_track=HALF_TRACK),
        )


def test_a_drive_whose_mass_matrix_inverse_overflows_is_refused() -> None:
    chassis = dd.Chassis(mass=1.0, yaw_inertia=1.0, wheel_radius=1e-160, half_track=1.0)
    wheel = dd.WheelDrive(effective_inertia=0.0, voltage_gain=1.0, damping=1.0)
    with pytest.raises(ValueError, match=r"`chassis.wheel_radius` = .*determinant of the mass matrix"):
        dd.CoupledDrive(chassis=chassis, right=wheel)
