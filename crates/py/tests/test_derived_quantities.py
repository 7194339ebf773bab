"""Constructors refuse valid parameters whose derived quantities overflow or vanish
(the sweep of the Rust constructors), raising ``ParameterError`` (a ``ValueError``)
with the core's message: the parameter given, its value and the rule."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

import diffdrive as dd


def chassis() -> dd.Chassis:
    return dd.Chassis(mass=1.5, yaw_inertia=0.004, wheel_radius=0.03, half_track=0.06)


def wheel(**kw: float) -> dd.WheelDrive:
    args = {"effective_inertia": 2e-5, "voltage_gain": 0.3, "damping": 0.02} | kw
    return dd.WheelDrive(**args)


def geometry(r: float, b: float) -> dd.WheelGeometry:
    return dd.WheelGeometry(wheel_radius=r, half_track=b)


def strong_drive() -> dd.CoupledDrive:
    return dd.CoupledDrive(chassis=chassis(), right=wheel(voltage_gain=1e3))


CASES: list[tuple[Callable[[], Any], str, str]] = [
    (lambda: dd.CoupledDrive(chassis=chassis(), right=wheel(effective_inertia=1e308),
                             left=wheel(effective_inertia=1e300)),
     "right.effective_inertia", "determinant"),
    (lambda: dd.CoupledDrive(chassis=chassis(), right=wheel(damping=1e308), left=wheel()),
     "right.damping", "fastest wheel rate"),
    (lambda: dd.CoupledDrive(chassis=chassis(), right=wheel(), rolling_resistance=1e300, gravity=1e10),
     "rolling_resistance", "rolling-resistance torque"),
    (lambda: dd.PwmCoupledDrive(drive=strong_drive(),
                                right_driver=dd.PwmDriver(supply_voltage=1e305, back_emf_per_speed=1.0),
                                left_driver=dd.PwmDriver(supply_voltage=7.2, back_emf_per_speed=0.19)),
     "right_driver.supply_voltage", "full-duty wheel acceleration"),
    (lambda: dd.PwmDriver(supply_voltage=5e-324, back_emf_per_speed=1.0),
     "supply_voltage", "voltage per percent"),
    (lambda: dd.PwmDriver(supply_voltage=1e300, back_emf_per_speed=1e-10),
     "supply_voltage", "no-load speed"),
    (lambda: dd.SpeedMap.from_gains(input_gain=1e308, decay_rate=1.0, friction_rate=1.0, supply_voltage=10.0),
     "input_gain", "full-duty forcing"),
    (lambda: dd.UavDrive(speed_map=dd.SpeedMap(duties=[-100, 100], speeds=[-1e308, 1e308]),
                         geometry=geometry(10.0, 0.06)),
     "speed_map.speed", "rim speed"),
    (lambda: dd.UavEmulator(drive=dd.UavDrive(speed_map=dd.SpeedMap(duties=[-100, 100], speeds=[-1e-10, 1e-10]),
                                              geometry=geometry(1e-10, 0.06)),
                            speed_fraction=5e-324),
     "speed_fraction", "flight speed"),
    (lambda: dd.OrbitGuidance(center=(0.0, 0.0), radius=5e-324, speed=1.0, convergence_gain=1.0, heading_gain=1.0),
     "radius", "smallest distance"),
    (lambda: dd.MasterSlave(ratio=0.0, geometry=geometry(1e300, 1e-10)),
     "geometry.wheel_radius", "heading rate"),
    (lambda: dd.MasterSlaveDrive(configuration=dd.MasterSlave(ratio=0.5, geometry=geometry(0.03, 0.06)),
                                 input_gain=1e308, decay_rate=1e-10),
     "input_gain", "steady gain"),
    (lambda: dd.MasterSlaveDrive.from_motor(dd.MasterSlave(ratio=0.5, geometry=geometry(3e306, 3e306)),
                                            dd.DcMotor.illustrative_soccer()),
     "configuration.geometry.wheel_radius", "transfer-function gain"),
]


@pytest.mark.parametrize(("build", "name", "quantity"), CASES, ids=[c[1] + ":" + c[2] for c in CASES])
def test_derived_quantities_out_of_range_raise_naming_the_parameter(
    build: Callable[[], Any], name: str, quantity: str
) -> None:
    with pytest.raises(ValueError, match=rf"^parameter `{name}` = \S+: makes the derived [^=]*{quantity}") as info:
        build()
    assert isinstance(info.value, dd.ParameterError)
    assert "which must be finite" in str(info.value)


def test_moderate_parameters_still_build() -> None:
    drive = dd.CoupledDrive(chassis=chassis(), right=wheel(), rolling_resistance=0.1)
    driver = dd.PwmDriver(supply_voltage=7.2, back_emf_per_speed=0.19)
    assert dd.PwmCoupledDrive(drive=drive, right_driver=driver).drive == drive
    speed_map = dd.SpeedMap.from_gains(input_gain=430.0, decay_rate=28.8, friction_rate=2.0, supply_voltage=7.2)
    uav = dd.UavDrive(speed_map=speed_map, geometry=geometry(0.03, 0.06))
    assert np.isfinite(uav.max_speed)
    configuration = dd.MasterSlave(ratio=0.5, geometry=geometry(0.03, 0.06))
    assert dd.MasterSlaveDrive.from_motor(configuration, dd.DcMotor.illustrative_soccer()).decay_rate > 0
