"""Models against their closed forms (the notes, as corrected), and the frozen-object
protocol."""

from __future__ import annotations

import copy
import math
import pickle
from typing import Any

import numpy as np
import pytest
from conftest import W2, coupled_f, w2_model

import diffdrive


def all_models() -> list[Any]:
    hand = diffdrive.HandPoint(offset=0.1)
    circle = diffdrive.CircleReference(center=(0.5, -1.0), radius=2.0, angular_rate=0.5, robots=8)
    eight = diffdrive.FigureEightReference(center=(0, 0), half_width=1, half_height=0.5, angular_rate=0.3, robots=2)
    motor = diffdrive.DcMotor.illustrative_soccer()
    friction = diffdrive.DcMotor(
        resistance=2, torque_constant=0.01, speed_constant=0.01, gear_ratio=19, rotor_inertia=1e-6,
        load_inertia=4.6e-4, viscous_friction=2e-4,
    )
    geometry = diffdrive.WheelGeometry(wheel_radius=0.03, half_track=0.06)
    speed_map = diffdrive.SpeedMap.from_motor_model(friction, supply_voltage=6.0, samples=11)
    emulator = diffdrive.UavEmulator(drive=diffdrive.UavDrive(speed_map=speed_map, geometry=geometry), speed_fraction=0.5)
    orbit = diffdrive.OrbitGuidance(center=(0, 1), radius=2, speed=0.2, convergence_gain=1, heading_gain=2, direction="clockwise")
    master_slave = diffdrive.MasterSlave(ratio=0.5, geometry=geometry)
    return [
        diffdrive.Unicycle(),
        geometry,
        diffdrive.Chassis(mass=1.5, yaw_inertia=0.004, wheel_radius=0.03, half_track=0.06),
        diffdrive.WheelDrive(effective_inertia=2e-5, voltage_gain=0.3, damping=0.02),
        w2_model(),
        diffdrive.CoupledDrive(chassis=w2_model().chassis, right=w2_model().right, rolling_resistance=0.2, gravity=9.8),
        diffdrive.PwmCoupledDrive.from_motors(
            chassis=w2_model().chassis, right_motor=motor, left_motor=friction, hub_and_wheel_inertia=1e-5,
            supply_voltage=6.0,
        ),
        motor,
        friction,
        motor.first_order(),
        motor.current_driven(),
        friction.current_driven(),
        diffdrive.WheelAssembly.illustrative_soccer(),
        diffdrive.PwmDriver.for_motor(motor, supply_voltage=6.0),
        diffdrive.PwmMotor(motor=motor, supply_voltage=6.0),
        diffdrive.SwitchedPwm(command_period=0.01, switching_period=0.001),
        diffdrive.RollingResistance(rolling_resistance=0.5, mass=2.0),
        diffdrive.Battery(voltage=5.0, capacity_amp_hours=1.5),
        master_slave,
        diffdrive.MasterSlaveDrive.from_motor(master_slave, motor),
        hand,
        diffdrive.HandPointUnicycle(hand=hand),
        circle,
        eight,
        diffdrive.HandTracker(hand=hand, gain=(2.0, 3.0), reference=circle),
        diffdrive.HandTracker(hand=hand, gain=1.0, reference=eight),
        speed_map,
        emulator.drive,
        emulator.limits,
        emulator,
        orbit,
        diffdrive.GuidedUav(emulator=emulator, law=orbit),
        diffdrive.DormandPrince(rtol=1e-8, atol=1e-10, initial_step=1e-3),
        wheels := diffdrive.WheelCalibration(right_radius=0.031, left_radius=0.029, half_track=0.1),
        diffdrive.WheelKinematics(calibration=wheels),
        diffdrive.AxisLimits(
            min_velocity=-0.5, max_velocity=1.0, max_acceleration=2.0, max_deceleration=3.0,
            max_acceleration_reverse=1.0, max_deceleration_reverse=2.5, max_jerk=30.0,
        ),
        diffdrive.InductiveMotor(motor=friction, inductance=1e-4),
        diffdrive.OcvCurve.lithium_ion_cell(),
        diffdrive.LoadedBattery.illustrative_two_cell(),
        diffdrive.BatteryPwmDrive(
            chassis=w2_model().chassis, right_motor=motor, left_motor=friction, hub_and_wheel_inertia=1e-5,
            battery=diffdrive.LoadedBattery.flat(voltage=7.2, capacity_amp_hours=1.5, internal_resistance=0.1),
        ),
    ]


def test_every_public_class_is_covered() -> None:
    covered = {type(m).__name__ for m in all_models()}
    classes = {
        name
        for name in diffdrive.__all__
        if isinstance(getattr(diffdrive, name), type) and not issubclass(getattr(diffdrive, name), Exception)
    }
    # Results of a computation, not models: no constructor, so no pickling either.
    results = {"MotorFit", "SaturationReport"} | set(diffdrive.analysis.__all__)
    # Wrappers of a user's function (Model) or of other objects (WheelSpeedCascade):
    # their repr shows the wrapped objects, which need not eval back; pickling,
    # copying and == are checked in test_soundness.py.
    wrappers = {"Model", "WheelSpeedCascade"}
    results |= {"PwmRipple", "Supply", "BatteryDrain", "LifeComparison"}
    assert classes - results - wrappers == covered


@pytest.mark.parametrize("model", all_models(), ids=lambda m: type(m).__name__)
def test_frozen_protocol(model: Any) -> None:
    namespace = {name: getattr(diffdrive, name) for name in diffdrive.__all__}
    assert eval(repr(model), namespace) == model
    assert pickle.loads(pickle.dumps(model)) == model
    assert copy.deepcopy(model) == model
    assert hash(copy.copy(model)) == hash(model)
    assert model != object()
    assert type(model).__module__ == "diffdrive"
    assert type(model).__doc__
    attributes = [a for a in dir(model) if not a.startswith("_") and not callable(getattr(model, a))]
    for name in attributes:
        with pytest.raises(AttributeError):
            setattr(model, name, 1.0)


def test_equality_compares_parameters() -> None:
    a = diffdrive.WheelDrive(effective_inertia=2e-5, voltage_gain=0.3, damping=0.02)
    b = diffdrive.WheelDrive(effective_inertia=2e-5, voltage_gain=0.3, damping=0.03)
    assert a != b and a == copy.copy(a)
    assert len({a, b, copy.copy(a)}) == 2


def test_unicycle_derivative_and_exact_arc() -> None:
    u = diffdrive.Unicycle()
    assert u.derivative((1.0, 2.0, 0.3), (2.0, 0.5)) == pytest.approx(
        (2 * math.cos(0.3), 2 * math.sin(0.3), 0.5), abs=1e-15
    )
    # A constant (v, omega) traces a circle of radius v/omega (notes §6).
    v, w, psi, dt = 1.2, 0.7, 0.4, 0.9
    x, y, heading = u.step((0.0, 0.0, psi), (v, w), dt, method="exact")
    rho = v / w
    assert x == pytest.approx(rho * (math.sin(psi + w * dt) - math.sin(psi)), abs=1e-14)
    assert y == pytest.approx(-rho * (math.cos(psi + w * dt) - math.cos(psi)), abs=1e-14)
    assert heading == pytest.approx(psi + w * dt, abs=1e-15)
    assert u.step((0, 0, 0), (1.0, 0.0), 2.0, method="exact") == (2.0, 0.0, 0.0)


def test_coupled_drive_mass_matrix_and_derivative() -> None:
    model = w2_model()
    p = W2
    big_a = p["r"] ** 2 * (p["M"] / 4 + p["J"] / (4 * p["b"] ** 2))
    big_b = p["r"] ** 2 * (p["M"] / 4 - p["J"] / (4 * p["b"] ** 2))
    mass = np.array([[p["Je"] + big_a, big_b], [big_b, p["Je"] + big_a]])
    np.testing.assert_allclose(model.mass_matrix, mass, rtol=1e-15)
    np.testing.assert_allclose(model.mass_matrix_inverse, np.linalg.inv(mass), rtol=1e-12)
    state = np.array([0.1, 0.2, 0.3, 40.0, 35.0])
    inputs = np.array([6.0, 5.0])
    want = coupled_f(state[None], inputs[None])[0]
    np.testing.assert_allclose(model.derivative(state, inputs), want, rtol=1e-13)
    assert model.left == model.right


def test_decoupled_wheels_when_j_equals_m_b_squared() -> None:
    # With J = M b², B = 0: each wheel sees J_e + M r²/2 alone (notes §5).
    m, b, r = 2.0, 0.1, 0.05
    chassis = diffdrive.Chassis(mass=m, yaw_inertia=m * b * b, wheel_radius=r, half_track=b)
    wheel = diffdrive.WheelDrive(effective_inertia=1e-4, voltage_gain=0.2, damping=0.01)
    matrix = diffdrive.CoupledDrive(chassis=chassis, right=wheel).mass_matrix
    assert matrix[0, 1] == pytest.approx(0.0, abs=1e-18)
    assert matrix[0, 0] == pytest.approx(1e-4 + m * r * r / 2, rel=1e-14)


def test_hand_point_maps_invert_each_other_and_broadcast() -> None:
    hand = diffdrive.HandPoint(offset=0.25)
    psi = np.linspace(-3, 3, 7)[:, None]
    u1 = np.array([0.3, -0.2, 1.0])
    v, w = hand.unicycle_input(psi, u1, 0.5)
    assert v.shape == w.shape == (7, 3)
    z1, z2 = hand.hand_velocity(psi, v, w)
    np.testing.assert_allclose(z1, np.broadcast_to(u1, (7, 3)), atol=1e-14)
    np.testing.assert_allclose(z2, 0.5, atol=1e-14)
    zx, zy = hand.position(1.0, 2.0, math.pi / 2)
    assert isinstance(zx, float) and (zx, zy) == pytest.approx((1.0, 2.25), abs=1e-15)
    t = hand.input_matrix(0.3)
    assert np.linalg.det(t) == pytest.approx(0.25)
    # 0-d arrays give floats, as NumPy scalars would.
    assert isinstance(hand.position(np.float64(1.0), np.array(2.0), 0)[0], float)
    with pytest.raises(ValueError, match=r"shapes cannot be broadcast together: `x` \(3,\), `y` \(4,\)"):
        hand.position(np.zeros(3), np.zeros(4), 0.0)


def test_elementwise_accepts_lists_ints_and_strided_arrays() -> None:
    hand = diffdrive.HandPoint(offset=1.0)
    base = np.arange(12.0).reshape(3, 4)
    strided = base[:, ::2]
    a = hand.position(strided, [1, 2], 0)
    b = hand.position(np.ascontiguousarray(strided), np.array([1.0, 2.0]), 0.0)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])
    with pytest.raises(TypeError, match="`heading` has dtype complex128"):
        hand.position(0.0, 0.0, np.array([1j]))
    big = np.linspace(0, 1, 100_000)
    zx, _ = hand.position(big, 0.0, 0.0)
    np.testing.assert_allclose(zx, big + 1.0)


def test_circle_reference_and_tracker_control() -> None:
    circle = diffdrive.CircleReference(center=(0.5, -1.0), radius=2.0, angular_rate=0.5, robots=4)
    (zx, zy), (dx, dy) = circle.reference(1, 2.0)
    phase = 2 * math.pi / 4
    assert circle.phase(1) == pytest.approx(phase)
    assert (zx, zy) == pytest.approx((0.5 + 2 * math.cos(1.0 + phase), -1 + 2 * math.sin(1.0 + phase)))
    assert (dx, dy) == pytest.approx((-1.0 * math.sin(1.0 + phase), 1.0 * math.cos(1.0 + phase)))
    hand = diffdrive.HandPoint(offset=0.1)
    tracker = diffdrive.HandTracker(hand=hand, gain=2.0, reference=circle)
    assert tracker.gain == (2.0, 2.0)
    state = (0.3, 0.1, 0.2)
    z = hand.position(*state)
    u = (dx + 2 * (zx - z[0]), dy + 2 * (zy - z[1]))
    assert tracker.control(1, 2.0, state) == pytest.approx(hand.unicycle_input(0.2, *u), abs=1e-14)
