"""Every class of bad input gives a documented exception with a useful message."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

import diffdrive

U = diffdrive.Unicycle()


def chassis(**overrides: float) -> diffdrive.Chassis:
    kwargs = dict(mass=1.5, yaw_inertia=0.004, wheel_radius=0.03, half_track=0.06)
    kwargs.update(overrides)
    return diffdrive.Chassis(**kwargs)


@pytest.mark.parametrize("name", ["mass", "yaw_inertia", "wheel_radius", "half_track"])
@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_non_finite_parameter_names_it(name: str, value: float) -> None:
    with pytest.raises(diffdrive.ParameterError, match=rf"`{name}` = (NaN|inf|-inf) is not finite"):
        chassis(**{name: value})


@pytest.mark.parametrize("name", ["mass", "yaw_inertia", "wheel_radius", "half_track"])
def test_non_positive_parameter_names_it_and_the_rule(name: str) -> None:
    with pytest.raises(diffdrive.ParameterError, match=rf"parameter `{name}` = -2 must be > 0"):
        chassis(**{name: -2.0})


def test_parameter_error_is_a_value_error() -> None:
    assert issubclass(diffdrive.ParameterError, ValueError)
    with pytest.raises(ValueError):
        diffdrive.WheelDrive(effective_inertia=-1.0, voltage_gain=0.3, damping=0.02)
    with pytest.raises(diffdrive.ParameterError, match="`offset` = 0: must be non-zero"):
        diffdrive.HandPoint(offset=0.0)
    with pytest.raises(diffdrive.ParameterError, match="`gain.y` = -1 must be > 0"):
        diffdrive.HandTracker(
            hand=diffdrive.HandPoint(offset=0.1),
            gain=(1.0, -1.0),
            reference=diffdrive.CircleReference(center=(0, 0), radius=1, angular_rate=1, robots=1),
        )


def test_wrong_argument_types_are_type_errors() -> None:
    with pytest.raises(TypeError):
        diffdrive.Chassis(mass="heavy", yaw_inertia=0.004, wheel_radius=0.03, half_track=0.06)  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        diffdrive.Chassis(1.5, 0.004, 0.03, 0.06)  # type: ignore[misc]
    with pytest.raises(TypeError):
        diffdrive.CoupledDrive(chassis=chassis(), right=chassis())  # type: ignore[arg-type]


@pytest.mark.parametrize("dt", [-0.01, 0.0, math.nan, math.inf])
def test_bad_dt(dt: float) -> None:
    with pytest.raises(diffdrive.ParameterError, match=r"`dt` = .* (must be > 0|is not finite)"):
        U.step((0, 0, 0), (1, 0), dt)
    with pytest.raises(diffdrive.ParameterError, match=r"`dt`"):
        diffdrive.rollout(U, np.zeros(3), np.zeros((1, 2, 2)), dt)


def test_step_shapes() -> None:
    with pytest.raises(ValueError, match=re.escape("`state` has shape (2,), expected (3,)")):
        U.step((0, 0), (1, 0), 0.1)
    with pytest.raises(ValueError, match=re.escape("`input` has shape (3,), expected (2,)")):
        U.step((0, 0, 0), [1, 0, 0], 0.1)
    with pytest.raises(ValueError, match=re.escape("`state` has shape (1, 3), expected (3,)")):
        U.step(np.zeros((1, 3)), (1, 0), 0.1)
    with pytest.raises(TypeError, match="`state` holds complex"):
        U.step((0, 0, 1j), (1, 0), 0.1)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="`input` holds str"):
        U.step((0, 0, 0), (1, "a"), 0.1)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="unknown method 'midpoint'"):
        U.step((0, 0, 0), (1, 0), 0.1, method="midpoint")  # type: ignore[arg-type]


def test_exact_is_refused_where_there_is_no_closed_form() -> None:
    from conftest import w2_model

    with pytest.raises(ValueError, match="method 'exact' is not available for CoupledDrive"):
        w2_model().step((0, 0, 0, 0, 0), (1, 1), 0.01, method="exact")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="method 'exact' is not available for CoupledDrive"):
        diffdrive.rollout(w2_model(), np.zeros(5), np.zeros((1, 2, 2)), 0.01, method="exact")


@pytest.mark.parametrize(
    ("x0", "u", "message"),
    [
        (np.zeros((4, 2)), np.zeros((4, 5, 2)), "`initial_state` has shape (4, 2), expected (N, 3), (1, 3) or (3,)"),
        (np.zeros((4, 3, 1)), np.zeros((4, 5, 2)), "`initial_state` has shape (4, 3, 1)"),
        (np.zeros((4, 3)), np.zeros((4, 5)), "`control` has shape (4, 5), expected (N, T, 2)"),
        (np.zeros((4, 3)), np.zeros((4, 5, 3)), "`control` has shape (4, 5, 3), expected (N, T, 2)"),
        (np.zeros((4, 3)), np.zeros((3, 5, 2)), "the numbers of robots disagree (model: 1, initial_state: 4, control: 3)"),
    ],
)
def test_rollout_shapes(x0: np.ndarray, u: np.ndarray, message: str) -> None:
    with pytest.raises(ValueError, match=re.escape(message)):
        diffdrive.rollout(U, x0, u, 0.1)


def test_steps_must_match_the_control() -> None:
    with pytest.raises(ValueError, match=re.escape("does not match steps=4: its second axis must be 4 or 1")):
        diffdrive.rollout(U, np.zeros(3), np.zeros((1, 3, 2)), 0.1, steps=4)


def test_zero_size_batches() -> None:
    with pytest.raises(ValueError, match="a rollout needs at least one robot"):
        diffdrive.rollout(U, np.zeros((0, 3)), np.zeros((1, 5, 2)), 0.1)
    with pytest.raises(ValueError, match="a rollout needs at least one robot"):
        diffdrive.rollout(U, np.zeros((1, 3)), np.zeros((0, 5, 2)), 0.1)
    with pytest.raises(ValueError, match="`model` is an empty sequence"):
        diffdrive.rollout([], np.zeros(3), np.zeros((1, 5, 2)), 0.1)
    with pytest.raises(ValueError, match="a rollout needs at least one robot"):
        diffdrive.rollout_closed_loop(U, _tracker(), np.zeros((0, 3)), 10, 0.1)


def _tracker() -> diffdrive.HandTracker:
    return diffdrive.HandTracker(
        hand=diffdrive.HandPoint(offset=0.1),
        gain=2.0,
        reference=diffdrive.CircleReference(center=(0, 0), radius=1, angular_rate=0.5, robots=4),
    )


@pytest.mark.parametrize(
    ("bad", "dtype"),
    [
        (np.zeros((1, 5, 2), dtype=np.complex128), "complex128"),
        (np.zeros((1, 5, 2), dtype=object), "object"),
        (np.full((1, 5, 2), "a"), "<U1"),
        (np.zeros((1, 5, 2), dtype="datetime64[s]"), "datetime64"),
        ([[["1", "2"]]], "<U1"),
        ([[[1.0, None]]], "object"),
    ],
)
def test_unusable_dtypes_are_type_errors(bad: object, dtype: str) -> None:
    with pytest.raises(TypeError, match=rf"`control` has dtype {re.escape(dtype)}.*; expected real numbers"):
        diffdrive.rollout(U, np.zeros(3), bad, 0.1)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="`initial_state` has dtype"):
        diffdrive.rollout(U, np.asarray(bad).reshape(-1)[:1].repeat(3), np.zeros((1, 2, 2)), 0.1)


def test_ragged_input_is_a_value_error() -> None:
    with pytest.raises(ValueError):
        diffdrive.rollout(U, [[0, 0, 0], [0, 0]], np.zeros((1, 2, 2)), 0.1)


def test_bad_out() -> None:
    x0, u = np.zeros((2, 3)), np.zeros((2, 4, 2))
    with pytest.raises(ValueError, match=re.escape("`out` has shape (2, 4, 3), expected (2, 5, 3)")):
        diffdrive.rollout(U, x0, u, 0.1, out=np.empty((2, 4, 3)))
    with pytest.raises(TypeError, match="`out` has dtype float32, expected float64"):
        diffdrive.rollout(U, x0, u, 0.1, out=np.empty((2, 5, 3), dtype=np.float32))
    with pytest.raises(TypeError, match="`out` must be a numpy.ndarray of float64, got list"):
        diffdrive.rollout(U, x0, u, 0.1, out=[0.0] * 30)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="`out` must be C-contiguous"):
        diffdrive.rollout(U, x0, u, 0.1, out=np.empty((2, 5, 6))[:, :, ::2])
    frozen = np.empty((2, 5, 3))
    frozen.flags.writeable = False
    with pytest.raises(ValueError, match="`out` cannot be written"):
        diffdrive.rollout(U, x0, u, 0.1, out=frozen)
    # An `out` that is also an input acts as if the input had been copied (NumPy's
    # rule for ufuncs; issue 11, item 1), rather than being refused.
    shared = np.ones((2, 3))
    expected = diffdrive.rollout(U, shared.copy(), u, 0.1, final_only=True)
    assert diffdrive.rollout(U, shared, u, 0.1, out=shared, final_only=True) is shared
    np.testing.assert_array_equal(shared, expected)


def test_bad_model_and_controller() -> None:
    with pytest.raises(TypeError, match="`model` must be a model with dynamics .* got int"):
        diffdrive.rollout(3, np.zeros(3), np.zeros((1, 2, 2)), 0.1)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="item 1 is HandPoint"):
        diffdrive.rollout([U, diffdrive.HandPoint(offset=1)], np.zeros(3), np.zeros((1, 2, 2)), 0.1)  # type: ignore[list-item]
    with pytest.raises(TypeError, match="`model` must be a Unicycle .* for a HandTracker"):
        from conftest import w2_model

        diffdrive.rollout_closed_loop(w2_model(), _tracker(), np.zeros(5), 3, 0.1)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="`controller` must be a callable .* or one of"):
        diffdrive.rollout_closed_loop(U, U, np.zeros(3), 3, 0.1)  # type: ignore[arg-type]


def test_check_finite_names_robot_and_step() -> None:
    u = np.zeros((3, 10, 2))
    u[2, 4, 0] = np.inf
    with pytest.raises(diffdrive.NonFiniteStateError, match="robot 2 at step 4"):
        diffdrive.rollout(U, np.zeros(3), u, 0.1, check_finite=True)
    # The check is on by default; without it the non-finite values are propagated.
    with pytest.raises(diffdrive.NonFiniteStateError, match="robot 2 at step 4"):
        diffdrive.rollout(U, np.zeros(3), u, 0.1)
    assert not np.isfinite(diffdrive.rollout(U, np.zeros(3), u, 0.1, check_finite=False)[2, -1]).all()


def test_huge_output_fails_up_front() -> None:
    with pytest.raises(MemoryError, match="`output` would need"):
        diffdrive.rollout(U, np.zeros(3), np.zeros((1, 1, 2)), 0.1, steps=2**62)


def test_counts_and_huge_numbers_are_parameter_errors() -> None:
    with pytest.raises(diffdrive.ParameterError, match="`robots` = -1 must be a non-negative integer"):
        diffdrive.CircleReference(center=(0, 0), radius=1.0, angular_rate=1.0, robots=-1)
    with pytest.raises(diffdrive.ParameterError, match="`mass` = inf is not finite"):
        diffdrive.Chassis(mass=10**400, yaw_inertia=1.0, wheel_radius=1.0, half_track=1.0)
    with pytest.raises(diffdrive.ParameterError, match="`steps` = -3"):
        diffdrive.rollout(U, np.zeros(3), np.zeros((1, 1, 2)), 0.1, steps=-3)
    with pytest.raises(TypeError, match="`steps` must be an integer, got float"):
        diffdrive.rollout_closed_loop(U, _tracker(), np.zeros(3), 2.5, 0.1)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="^`x`: "):
        diffdrive.HandPoint(offset=0.1).position([1.0, [2.0, 3.0]], 0.0, 0.0)


def test_misaligned_arrays_are_copied() -> None:
    raw = np.zeros(3 * 8 + 1, dtype=np.uint8)
    x0 = raw[1:].view(np.float64).reshape(1, 3)
    assert x0.flags.c_contiguous and not x0.flags.aligned
    out = diffdrive.rollout(U, x0, np.ones((1, 2, 2)), 0.5)
    np.testing.assert_array_equal(out, diffdrive.rollout(U, np.zeros((1, 3)), np.ones((1, 2, 2)), 0.5))
