"""Sound under every input (issue 11): aliasing of ``out=``, honest error messages,
pickling of every public class, ``threads=``, and constructors that refuse
parameters whose derived quantities are not finite."""

from __future__ import annotations

import copy
import ctypes
import inspect
import pickle
import re
import sys
import threading
import time
from typing import Any

import numpy as np
import pytest

import diffdrive
from conftest import w2_model
from diffdrive import _diffdrive as ext
from test_models import all_models

U = diffdrive.Unicycle()


# --------------------------------------------------------------------------------
# Item 1: `out=` overlapping an input through another base object
# --------------------------------------------------------------------------------

N, T = 16, 40


def _controls() -> np.ndarray:
    u = np.empty((N, T, 2))
    u[..., 0] = 0.5 + 0.01 * np.arange(N)[:, None]
    u[..., 1] = 0.8 - 0.02 * np.arange(T)[None, :]
    return u


def _expected(x0: np.ndarray, u: np.ndarray) -> np.ndarray:
    return diffdrive.rollout(U, x0.copy(), u.copy(), 0.01)


def test_out_aliasing_control_through_a_memoryview_acts_as_if_copied() -> None:
    u = _controls()
    x0 = np.zeros((N, 3))
    expected = _expected(x0, u)
    out = np.zeros((N, T + 1, 3))
    flat = out.reshape(-1)
    flat[: u.size] = u.ravel()
    alias = memoryview(flat[: u.size].reshape(N, T, 2))
    result = diffdrive.rollout(U, x0, alias, 0.01, out=out)
    assert result is out
    np.testing.assert_array_equal(out, expected)


def test_out_aliasing_through_two_frombuffer_views_of_one_bytearray() -> None:
    u = _controls()
    x0 = np.linspace(0, 1, 3 * N).reshape(N, 3)
    expected = _expected(x0, u)
    raw = bytearray(8 * N * (T + 1) * 3)
    out = np.frombuffer(raw, dtype=np.float64).reshape(N, T + 1, 3)
    # The initial states sit in the output's memory, at the start of robot 3's rows.
    x0_view = np.frombuffer(raw, dtype=np.float64, count=3 * N, offset=8 * 3 * (T + 1) * 3)
    x0_view = x0_view.reshape(N, 3)
    x0_view[...] = x0
    assert x0_view.base is not out.base or x0_view.base is raw
    diffdrive.rollout(U, x0_view, u, 0.01, out=out)
    np.testing.assert_array_equal(out, expected)


def test_out_aliasing_through_ctypes() -> None:
    u = _controls()
    x0 = np.zeros((N, 3))
    expected = _expected(x0, u)
    buffer = (ctypes.c_double * (N * (T + 1) * 3))()
    out = np.ctypeslib.as_array(buffer).reshape(N, T + 1, 3)
    pointer = ctypes.cast(ctypes.addressof(buffer) + 8 * 5, ctypes.POINTER(ctypes.c_double))
    alias = np.ctypeslib.as_array(pointer, shape=(N, T, 2))
    alias[...] = u
    diffdrive.rollout(U, x0, alias, 0.01, out=out)
    np.testing.assert_array_equal(out, expected)


def test_out_aliasing_initial_state_in_closed_loop() -> None:
    tracker = diffdrive.HandTracker(
        hand=diffdrive.HandPoint(offset=0.1),
        gain=2.0,
        reference=diffdrive.CircleReference(center=(0, 0), radius=1.0, angular_rate=0.5, robots=N),
    )
    x0 = np.linspace(-1, 1, 3 * N).reshape(N, 3)
    expected = diffdrive.rollout_closed_loop(U, tracker, x0.copy(), T, 0.01, final_only=True)
    out = x0  # the same array as input and output
    diffdrive.rollout_closed_loop(U, tracker, x0, T, 0.01, final_only=True, out=out)
    np.testing.assert_array_equal(out, expected)


def test_out_that_does_not_overlap_is_written_in_place_without_copies() -> None:
    u = _controls()
    x0 = np.zeros((N, 3))
    out = np.zeros((N, T + 1, 3))
    assert diffdrive.rollout(U, x0, u, 0.01, out=out) is out
    np.testing.assert_array_equal(out, _expected(x0, u))


# --------------------------------------------------------------------------------
# Item 8: error messages
# --------------------------------------------------------------------------------


def test_integers_beyond_int64_convert_and_beyond_float64_are_named() -> None:
    # 2**70 is an integer like any other: converted to float64 (it fits).
    got = diffdrive.rollout(U, np.zeros(3), [[[2**70, 0]]], 1e-30, steps=1, final_only=True)
    assert np.isfinite(got).all()
    with pytest.raises(diffdrive.ParameterError, match=r"`control` holds an integer too large for float64"):
        diffdrive.rollout(U, np.zeros(3), [[[10**400, 0]]], 0.01)
    # Objects that are not numbers keep the dtype message.
    with pytest.raises(TypeError, match=r"`control` has dtype object"):
        diffdrive.rollout(U, np.zeros(3), [[[None, 0]]], 0.01)


def test_byte_swapped_out_is_named_as_such() -> None:
    out = np.zeros((1, 2, 3), dtype=">f8" if np.little_endian else "<f8")
    with pytest.raises(TypeError, match=r"non-native byte order"):
        diffdrive.rollout(U, np.zeros(3), np.zeros((1, 1, 2)), 0.01, steps=1, out=out)


@pytest.mark.parametrize(
    "call, name",
    [
        (lambda: diffdrive.rollout(U, np.zeros(3), np.zeros((1, 1, 2)), np.array([0.01])), "dt"),
        (lambda: diffdrive.Chassis(mass="2", yaw_inertia=1, wheel_radius=0.1, half_track=0.2), "mass"),
        (lambda: U.step((0, 0, 0), (1, 0), "0.1"), "dt"),
        (lambda: diffdrive.HandPoint(offset=[0.1]), "offset"),
    ],
)
def test_a_bad_scalar_names_its_parameter(call: Any, name: str) -> None:
    with pytest.raises(TypeError, match=rf"`{name}` must be a real number"):
        call()


def test_inadmissible_control_names_the_argument_control() -> None:
    drive = diffdrive.PwmMotor(motor=diffdrive.DcMotor.illustrative_soccer(), supply_voltage=6.0)
    with pytest.raises(ValueError) as error:
        diffdrive.rollout(drive, np.zeros(1), np.full((1, 3, 1), 500.0), 0.001)
    assert "`control`" in str(error.value) and "`controls`" not in str(error.value)


def test_shapes_of_one_dimensional_logs_print_like_numpy() -> None:
    times = np.linspace(0, 3, 300)
    with pytest.raises(ValueError, match=re.escape("(300,)")) as error:
        diffdrive.identify_motor(times, np.ones(299), np.zeros(300))
    assert "(300)" not in str(error.value) and "(299,)" in str(error.value)


def test_state_integer_beyond_float64_is_refused_not_inf() -> None:
    with pytest.raises(diffdrive.ParameterError, match=r"`state` holds an integer too large"):
        U.step((10**400, 0, 0), (1, 0), 0.1)
    # A float infinity is an IEEE value the caller chose, not a conversion.
    assert U.step((float("inf"), 0, 0), (1, 0), 0.1)[0] == float("inf")


# --------------------------------------------------------------------------------
# Item 9: every public class pickles, copies and compares
# --------------------------------------------------------------------------------


def _public_classes() -> list[type]:
    return sorted(
        (
            value
            for name, value in vars(diffdrive).items()
            if inspect.isclass(value)
            and not name.startswith("_")
            and not issubclass(value, BaseException)
            and getattr(value, "__module__", "").startswith("diffdrive")
        ),
        key=lambda cls: cls.__name__,
    )


def _instances() -> dict[str, Any]:
    """One instance of every public class, built through the public API."""
    motor = diffdrive.DcMotor.illustrative_soccer()
    pwm = diffdrive.PwmMotor(motor=motor, supply_voltage=12.0)
    waveform = diffdrive.SwitchedPwm(command_period=0.01, switching_period=0.001)
    battery = diffdrive.Battery(voltage=12.0, capacity_amp_hours=2.0)
    loss = diffdrive.RollingResistance(rolling_resistance=0.02, mass=1.5)
    times = np.linspace(0.0, 2.0, 60)
    voltages = np.where(times < 1.0, 6.0, 3.0)
    speeds = diffdrive.rollout(
        motor, np.zeros(1), voltages[:-1].reshape(1, -1, 1), times[1] - times[0]
    )[0, :, 0]
    fit = diffdrive.identify_motor(times, voltages, speeds, fit_bias=True)
    duties = np.linspace(-100, 100, 41)
    calibration = diffdrive.calibrate_speed_map(
        duties, np.where(np.abs(duties) <= 5, 0.0, np.clip(duties, -80, 80) * 0.3),
        speed_tolerance=0.1,
    )
    drive = w2_model()
    n = 50
    t = np.linspace(0, 1, n)
    states = diffdrive.rollout(drive, np.zeros(5), np.full((1, n - 1, 2), 4.0), t[1] - t[0])[0]
    energy = diffdrive.trajectory_energy(
        right_motor=motor, left_motor=motor, wheel_radius=0.03, loss=loss,
        times=t, states=states, inputs=np.full((n - 1, 2), 4.0),
    )
    driver = diffdrive.PwmDriver.for_motor(motor, supply_voltage=6.0)
    _, _, report = driver.duty_cycles(np.array([1.0, 9.0]), 0.0)
    found: dict[str, Any] = {
        "MotorFit": fit,
        "Estimate": fit.k1,
        "SpeedCalibration": calibration,
        "DeadBand": calibration.dead_band,
        "SpeedSaturation": calibration.positive_saturation,
        "WheelPower": diffdrive.wheel_power(motor, np.array([1.0, 2.0]), 3.0),
        "WheelEnergy": energy.right,
        "TrajectoryEnergy": energy,
        "EnergyComparison": energy.compare(battery),
        "BatteryLife": diffdrive.battery_life(battery, 100.0, 60.0),
        "PwmComparison": diffdrive.compare_pwm(pwm, waveform, 0.0, [50.0, 20.0]),
        "PwmCheck": diffdrive.check_pwm(pwm, waveform, 0.0, [50.0, 20.0]),
        "SaturationReport": report,
        "WheelFit": diffdrive.calibrate_wheels(
            [(angles := np.linspace(0.0, 60.0, 31), angles, (0, 0, 0), (1.8, 0.01, 0.0)),
             (angles, -angles, (0, 0, 0), (0.0, 0.0, 18.0 - 6 * np.pi))],
            diffdrive.WheelCalibration(right_radius=0.03, left_radius=0.03, half_track=0.1),
            1e-3, 1e-3,
        ),
        "PwmRipple": diffdrive.InductiveMotor(motor=motor, inductance=1e-4).pwm_ripple(
            supply_voltage=7.2, duty=50.0, speed=3.0, switching_period=5e-5),
        "Supply": diffdrive.LoadedBattery.illustrative_two_cell().pwm_supply(0.5, [(motor, 60.0, 10.0)]),
    }
    drain = diffdrive.LoadedBattery.illustrative_two_cell().drain(
        motor, motor, t, 0.2 * states[:, 3:5], np.full((n - 1, 2), 60.0), brown_out_voltage=7.9)
    assert drain.brown_out_index is not None, "the instance carries a brown-out to round-trip"
    found["BatteryDrain"] = drain
    found["LifeComparison"] = drain.life(battery)
    # Model classes: the model suite's instances, one of each.
    for model in all_models():
        found.setdefault(type(model).__name__, model)
    # A user model pickles when its function does (a ufunc here: f(x, u) = x + u).
    found["Model"] = diffdrive.Model(np.add, 2, 2, state_names=["a", "b"])
    found["WheelSpeedCascade"] = diffdrive.WheelSpeedCascade(
        controller=found["HandTracker"], drive=found["CoupledDrive"], gain=0.02, limit=6.0
    )
    return found


def _same(a: Any, b: Any) -> bool:
    return type(a) is type(b) and a == b and repr(a) == repr(b)


def test_every_public_class_pickles_copies_and_compares() -> None:
    instances = _instances()
    classes = _public_classes()
    missing = [cls.__name__ for cls in classes if cls.__name__ not in instances]
    assert not missing, f"no example instance for {missing}: add one to _instances"
    for cls in classes:
        value = instances[cls.__name__]
        assert type(value) is cls
        assert cls.__eq__ is not object.__eq__, f"{cls.__name__} does not compare"
        assert value == value, cls.__name__
        for other in (
            pickle.loads(pickle.dumps(value)),
            pickle.loads(pickle.dumps(value, protocol=pickle.HIGHEST_PROTOCOL)),
            copy.copy(value),
            copy.deepcopy(value),
        ):
            assert _same(other, value), (cls.__name__, other, value)


def test_unpickled_results_keep_their_behaviour() -> None:
    fit = _instances()["MotorFit"]
    again = pickle.loads(pickle.dumps(fit))
    times = np.linspace(0, 1, 11)
    np.testing.assert_array_equal(again.predict(times, np.ones(11)), fit.predict(times, np.ones(11)))
    np.testing.assert_array_equal(again.covariance, fit.covariance)
    power = _instances()["WheelPower"]
    deep = copy.deepcopy(power)
    assert deep.current is not power.current and deep == power
    assert not (deep != power)


def test_restore_refuses_unknown_classes() -> None:
    with pytest.raises(ValueError, match="not a diffdrive result class"):
        ext._restore_result("Unicycle", ())


# --------------------------------------------------------------------------------
# Item 10: threads=
# --------------------------------------------------------------------------------


def test_rollouts_are_bit_identical_for_every_thread_count() -> None:
    rng = np.random.default_rng(7)
    n, t = 257, 64
    x0 = rng.normal(size=(n, 3))
    u = rng.normal(size=(n, t, 2))
    drive = w2_model()
    motor = diffdrive.DcMotor(
        resistance=2.0, torque_constant=0.01, speed_constant=0.01, gear_ratio=19.0,
        rotor_inertia=1e-6, load_inertia=4.605e-4, viscous_friction=1e-5,
    )
    tracker = diffdrive.HandTracker(
        hand=diffdrive.HandPoint(offset=0.1), gain=2.0,
        reference=diffdrive.CircleReference(center=(0, 0), radius=1.0, angular_rate=0.5, robots=n),
    )
    runs = {
        "unicycle": lambda k: diffdrive.rollout(U, x0, u, 0.01, threads=k),
        "euler": lambda k: diffdrive.rollout(U, x0, u, 0.01, method="euler", threads=k),
        "coupled": lambda k: diffdrive.rollout(drive, np.zeros(5), 3 * u, 0.001, threads=k),
        "tracker": lambda k: diffdrive.rollout_closed_loop(U, tracker, x0, t, 0.01, threads=k),
        # Tasks of 24, 16 and 8 robots for 1, 2 and 3 threads (264, 136 and 88
        # above), of a one-state model whose blocks step side by side in a task.
        "motor, 21 robots": lambda k: diffdrive.rollout(
            motor, x0[:21, :1], u[:21, :, :1], 0.001, method="exact", threads=k
        ),
    }
    for name, run in runs.items():
        reference = run(None)
        for k in (1, 2, 3, 8):
            got = run(k)
            assert got.tobytes() == reference.tobytes(), (name, k)


def test_threads_1_runs_on_the_calling_thread() -> None:
    """`threads=1` is the calling thread alone, not a pool of one worker the caller
    waits for: a Python law is called on the caller's thread, for a batch large
    enough that the default goes to the pool (8192 robots x 16 steps, over 2**16
    robot-steps), and the result is the pool's, bit for bit."""
    n, t = 8192, 16
    x0 = np.random.default_rng(12).normal(size=(n, 3))
    seen: set[int] = set()

    def law(time: float, x: np.ndarray) -> np.ndarray:
        seen.add(threading.get_ident())
        return np.stack([0.5 - 0.1 * x[:, 0], -x[:, 2] + 0.1 * time], axis=1)

    here = diffdrive.rollout_closed_loop(U, law, x0, t, 0.01, threads=1)
    assert seen == {threading.get_ident()}, "the law ran on another thread"
    seen.clear()
    pooled = diffdrive.rollout_closed_loop(U, law, x0, t, 0.01, threads=2)
    assert threading.get_ident() not in seen, "threads=2 ran on the calling thread"
    assert here.tobytes() == pooled.tobytes()
    u = np.random.default_rng(13).normal(size=(n, t, 2))
    assert (
        diffdrive.rollout(U, x0, u, 0.01, threads=1).tobytes()
        == diffdrive.rollout(U, x0, u, 0.01).tobytes()
    )


def test_small_rollouts_on_the_calling_thread_equal_the_pool_bit_for_bit() -> None:
    """A rollout small enough to stay on the calling thread (timed on its first
    robots, the rest kept there) computes the bits the pool computes for the same
    robots in a batch of over 2**16 robot-steps, which goes to the pool untimed;
    one robot alone (a block of one lane) computes its lane's bits too."""
    rng = np.random.default_rng(11)
    big, t = 70_000, 16
    x0 = rng.normal(size=(big, 3))
    u = rng.normal(size=(big, t, 2))
    motor = diffdrive.DcMotor(
        resistance=2.0, torque_constant=0.01, speed_constant=0.01, gear_ratio=19.0,
        rotor_inertia=1e-6, load_inertia=4.605e-4, viscous_friction=1e-5,
    )
    runs = {
        "unicycle": lambda n: diffdrive.rollout(U, x0[:n], u[:n], 0.01),
        "motor": lambda n: diffdrive.rollout(
            motor, x0[:n, :1], u[:n, :, :1], 0.001, method="exact", final_only=True
        ),
    }
    for name, run in runs.items():
        whole = run(big)
        for n in (1, 9, 64, 300):
            assert run(n).tobytes() == whole[:n].tobytes(), (name, n)


def _os_threads() -> int:
    """Threads of this process, from /proc (Linux)."""
    status = __import__("pathlib").Path("/proc/self/status").read_text()
    return int(next(line.split()[1] for line in status.splitlines() if line.startswith("Threads:")))


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="counts threads in /proc")
def test_pools_for_threads_are_kept_for_a_few_counts_only() -> None:
    # A pool per count is kept for later calls with that count, and only the four
    # most recent counts are kept: after cycling through the counts 11 to 20 the
    # pools of 17 to 20 (74 threads) are alive, and not those of 11 to 16 (81 more).
    x0, u = np.zeros((64, 3)), np.ones((64, 8, 2))
    reference = diffdrive.rollout(U, x0, u, 0.01)
    before = _os_threads()
    for _ in range(2):
        for k in range(11, 21):
            assert diffdrive.rollout(U, x0, u, 0.01, threads=k).tobytes() == reference.tobytes()
    kept = 17 + 18 + 19 + 20
    deadline = time.monotonic() + 10.0
    while _os_threads() > before + kept and time.monotonic() < deadline:
        time.sleep(0.05)  # dropped pools' threads end asynchronously
    time.sleep(0.2)
    assert kept <= _os_threads() <= before + kept, (before, _os_threads())


@pytest.mark.parametrize("threads, error", [
    (0, diffdrive.ParameterError), (-1, diffdrive.ParameterError),
    (10**6, diffdrive.ParameterError), (1.5, TypeError), ("2", TypeError), (True, TypeError),
])
def test_threads_is_validated_by_name(threads: Any, error: type) -> None:
    with pytest.raises(error, match="`threads`"):
        diffdrive.rollout(U, np.zeros(3), np.zeros((1, 1, 2)), 0.01, threads=threads)


def test_threads_and_environment_are_documented() -> None:
    for function in (diffdrive.rollout, diffdrive.rollout_closed_loop):
        doc = function.__doc__ or ""
        assert "threads" in doc and "RAYON_NUM_THREADS" in doc and "DIFFDRIVE_SIMD" in doc
    readme = (
        __import__("pathlib").Path(__file__).resolve().parents[3] / "README.md"
    ).read_text()
    assert "RAYON_NUM_THREADS" in readme and "DIFFDRIVE_SIMD" in readme


# --------------------------------------------------------------------------------
# Item 5: parameters whose derived quantities are not finite
# --------------------------------------------------------------------------------


@pytest.mark.parametrize("call, name", [
    (lambda: diffdrive.HandPoint(offset=5e-324), "offset"),
    (lambda: diffdrive.HandPoint(offset=1e308), "offset"),
    (lambda: diffdrive.CircleReference(center=(0, 0), radius=1e308, angular_rate=0.5, robots=1),
     "radius"),
    (lambda: diffdrive.DcMotor(resistance=5e-324, torque_constant=0.01, speed_constant=0.01,
                               gear_ratio=19.0, rotor_inertia=1e-6, load_inertia=4.6e-4),
     "resistance"),
    (lambda: diffdrive.Chassis(mass=5e-324, yaw_inertia=0.004, wheel_radius=0.03, half_track=0.06),
     "mass"),
])
def test_constructors_refuse_values_whose_derived_quantities_overflow(call: Any, name: str) -> None:
    with pytest.raises(diffdrive.ParameterError, match=rf"`{name}`"):
        call()


# --------------------------------------------------------------------------------
# Issue 11, items 2, 4 and 6: what the engine reads, checks and leaves behind
# --------------------------------------------------------------------------------


def _pwm_motor() -> diffdrive.PwmMotor:
    return diffdrive.PwmMotor(motor=diffdrive.DcMotor.illustrative_soccer(), supply_voltage=6.0)


def test_a_closed_loop_gain_the_step_cannot_follow_is_refused_up_front() -> None:
    """K dt = 3 is beyond RK4's 2.785: refused before any step, naming the rate (it
    returned all-NaN silently)."""
    tracker = diffdrive.HandTracker(
        hand=diffdrive.HandPoint(offset=0.1),
        gain=300.0,
        reference=diffdrive.CircleReference(center=(0.0, 0.0), radius=1.0, angular_rate=0.5, robots=4),
    )
    out = np.full((4, 11, 3), 7.0)
    with pytest.raises(diffdrive.ParameterError, match="closed-loop rate is 300"):
        diffdrive.rollout_closed_loop(U, tracker, np.zeros(3), 10, 0.01, robots=4, out=out)
    assert np.all(out == 7.0), "a refusal before the first step must leave out= as it was"
    ok = diffdrive.rollout_closed_loop(U, tracker, np.zeros(3), 10, 0.009, robots=4)
    assert np.all(np.isfinite(ok))


def test_divergence_is_reported_by_default_with_step_component_and_cause() -> None:
    u = np.ones((N, T, 2))
    u[5, 17, 0] = 1e300
    with pytest.raises(diffdrive.NonFiniteStateError) as e:
        diffdrive.rollout(U, np.zeros(3), u, 0.01)
    message = str(e.value)
    assert "robot 5" in message and "step 17" in message and "likely causes" in message, message
    # Off, the robot's rows simply carry the huge values on.
    quiet = diffdrive.rollout(U, np.zeros(3), u, 0.01, check_finite=False)
    assert np.max(np.abs(quiet[5])) > 1e10


def test_validation_errors_leave_out_untouched_and_run_errors_fill_it_with_nan() -> None:
    motor = _pwm_motor()
    duties = np.full((N, T, 1), 50.0)
    out = np.full((N, T + 1, 1), 7.0)
    too_large = 10.0 * motor.motor.rk4_stability_limit
    with pytest.raises(diffdrive.ParameterError):
        diffdrive.rollout(motor, np.zeros(1), duties, too_large, out=out)
    assert np.all(out == 7.0)
    # A duty beyond ±100 % is found when the engine reads it, during the run.
    duties[3, 30, 0] = 150.0
    with pytest.raises(diffdrive.ParameterError, match=r"\[3, 30\]"):
        diffdrive.rollout(motor, np.zeros(1), duties, 0.001, out=out)
    assert np.all(np.isnan(out))


def test_a_concurrent_writer_cannot_smuggle_in_an_inadmissible_duty() -> None:
    """Another thread sets every duty to 500 % while the rollout runs with the GIL
    released: whatever the rollout reads after that is checked as it is read, so it
    either finishes with only admissible duties read or refuses the row it read."""
    import threading

    motor = _pwm_motor()
    robots, steps = 4096, 4000
    duties = np.full((robots, steps, 1), 40.0)
    started = threading.Event()

    def write() -> None:
        started.wait()
        duties[:, steps // 2 :, 0] = 500.0

    writer = threading.Thread(target=write)
    writer.start()
    try:
        started.set()
        result = diffdrive.rollout(motor, np.zeros(1), duties, 0.001, final_only=True)
    except diffdrive.ParameterError as e:
        assert "not admissible" in str(e) and "500" in str(e), str(e)
    else:
        # The rollout read every row before the writer reached it: the result is the
        # one of the admissible duties.
        reference = diffdrive.rollout(motor, np.zeros(1), np.full((1, steps, 1), 40.0), 0.001, final_only=True)
        assert np.array_equal(result, np.broadcast_to(reference, result.shape))
    finally:
        writer.join()


# --------------------------------------------------------------------------------
# Large outputs reuse the memory of a dropped one
# --------------------------------------------------------------------------------


def _big_rollout(shift: float, *, final_only: bool = False) -> np.ndarray:
    """A Unicycle rollout whose trajectory is 4.9 MB (above the 4 MiB from which
    outputs are mappings), its inputs depending on ``shift``."""
    n, t = 1024, 200
    u = np.empty((n, t, 2))
    u[..., 0] = 0.5 + shift + 0.001 * np.arange(n)[:, None]
    u[..., 1] = np.sin(0.01 * np.arange(t))[None, :] - shift
    x0 = np.zeros((n, 3))
    return diffdrive.rollout(U, x0, u, 0.01, final_only=final_only)


def test_a_dropped_output_is_reused_and_rewritten_whole() -> None:
    first = _big_rollout(0.1)
    assert type(first.base).__name__ == "OutputMemory"
    assert first.flags.writeable and first.flags.c_contiguous
    at = first.ctypes.data
    # The reference of the second rollout, written into memory of its own.
    reference = _big_rollout(0.3).copy()
    del first
    second = _big_rollout(0.3)
    assert second.ctypes.data == at, "the dropped output's memory was not reused"
    # Every value rewritten: bit-equal to the rollout into fresh memory.
    assert np.array_equal(second.view(np.uint64), reference.view(np.uint64))


@pytest.mark.parametrize("method", ["rk4", "exact"])
def test_a_trajectory_written_by_streaming_stores_is_the_one_of_its_parts(method: str) -> None:
    # 1.85 MB: above the 1 MiB from which trajectories are written by streaming
    # stores (on AVX-512); its two parts, 0.97 MB at most, are written by ordinary
    # stores. Each robot's rows are the same bits either way.
    n, t = 128, 600
    rng = np.random.default_rng(11)
    x0 = rng.normal(size=(n, 3))
    u = np.empty((n, t, 2))
    u[..., 0] = 0.5 + 0.1 * rng.normal(size=(n, 1))
    u[..., 1] = np.sin(0.01 * np.arange(t))[None, :] + rng.normal(size=(n, 1))
    whole = diffdrive.rollout(U, x0, u, 0.01, method=method)
    assert whole.nbytes > 1 << 20
    cut = 61  # not a multiple of 8: the parts' last blocks are partial
    parts = [diffdrive.rollout(U, x0[a:b], u[a:b], 0.01, method=method) for a, b in ((0, cut), (cut, n))]
    assert all(p.nbytes < 1 << 20 for p in parts)
    assert np.concatenate(parts).tobytes() == whole.tobytes()


def test_an_output_with_a_live_view_is_not_reused() -> None:
    first = _big_rollout(0.1)
    view = first[17]
    kept = view.copy()
    at = first.ctypes.data
    del first
    others = [_big_rollout(0.2 + 0.1 * k) for k in range(3)]
    assert all(o.ctypes.data != at for o in others)
    assert np.array_equal(view, kept), "a view's memory was handed to another output"
    del view  # now the memory is free, and the most recent spare
    assert _big_rollout(0.5).ctypes.data == at
