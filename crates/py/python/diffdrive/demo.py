"""The diffdrive demo: ``python -m diffdrive demo``.

On built-in defaults for a robot-soccer-sized robot (2 kg, wheels of 3 cm radius,
12 cm track, the illustrative motor of ``DcMotor.illustrative_soccer()`` — **values
are illustrative**, not from a data sheet), it runs in a few seconds:

1. the motor's step response and the identification of k1, k2 from its own noisy,
   unevenly sampled log (notes §2, eq. (8));
2. PWM switched against averaged, and the largest switching period for an error
   bound (notes §3);
3. hand-point tracking of a figure eight, closed loop inside Rust (notes §8);
4. the master-slave circle of radius b(1 + α)/(1 − α) on the coupled dynamics
   (notes §7);
5. the UAV orbit emulation with its speed and turn-rate limits (notes §9);
6. the energy of a mission against the notes' 2.55 h battery figure (notes §4).

:func:`run_demo` returns the numbers as a :class:`DemoResult`; :func:`main` prints
the summary table and writes the PNGs (with matplotlib, the ``plot`` extra).
"""

from __future__ import annotations

import math
import os
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

import diffdrive as dd

__all__ = ["DemoResult", "Row", "PNG_NAMES", "format_summary", "main", "matplotlib_available", "run_demo"]

Array = NDArray[np.float64]

#: The PNG files the demo writes, in order (each in the output folder).
PNG_NAMES = (
    "motor_step_response.png",
    "pwm_switched_vs_averaged.png",
    "figure_eight_tracking.png",
    "figure_eight_time_series.png",
    "master_slave_circle.png",
    "uav_orbit.png",
    "uav_duty_cycles.png",
    "energy_mission.png",
)

# Illustrative robot (notes §4's 2 kg robot with 3 cm wheels; the rest made up).
MASS = 2.0  # kg
YAW_INERTIA = 0.004  # kg m^2
WHEEL_RADIUS = 0.03  # m
HALF_TRACK = 0.06  # m
SUPPLY_VOLTAGE = 6.0  # V
# The notes' §4 battery example: mu = 0.5, g = 9.8, 0.3 m/s, 5 V 1.5 Ah -> 2.55 h.
NOTES_ROLLING_RESISTANCE = 0.5
NOTES_GRAVITY = 9.8
NOTES_SPEED = 0.3  # m/s
NOTES_BATTERY = (5.0, 1.5)  # V, A h
NOTES_LIFE_HOURS = 2.55


@dataclass(frozen=True)
class Row:
    """One line of the summary table."""

    section: str
    quantity: str
    value: float
    unit: str
    reference: str = ""


@dataclass(frozen=True)
class DemoResult:
    """Everything the demo computed (SI units), and the PNGs it wrote."""

    rows: tuple[Row, ...]
    values: dict[str, float]
    pngs: tuple[Path, ...] = field(default_factory=tuple)
    out_dir: Path | None = None
    plot_message: str = ""


def matplotlib_available() -> bool:
    """Whether matplotlib (the ``plot`` extra) can be imported."""
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        return False
    return True


def _soccer_motor(viscous_friction: float = 0.0) -> dd.DcMotor:
    base = dd.DcMotor.illustrative_soccer()
    return dd.DcMotor(
        resistance=base.resistance,
        torque_constant=base.torque_constant,
        speed_constant=base.speed_constant,
        gear_ratio=base.gear_ratio,
        rotor_inertia=base.rotor_inertia,
        load_inertia=base.load_inertia,
        viscous_friction=viscous_friction,
    )


def _coupled_drive(rolling_resistance: float = 0.0, gravity: float = dd.STANDARD_GRAVITY) -> dd.CoupledDrive:
    motor = dd.DcMotor.illustrative_soccer()
    wheel = dd.WheelDrive.from_motor(
        motor,
        hub_and_wheel_inertia=dd.WheelAssembly.illustrative_soccer().wheel_inertia_without_robot,
    )
    chassis = dd.Chassis(mass=MASS, yaw_inertia=YAW_INERTIA, wheel_radius=WHEEL_RADIUS, half_track=HALF_TRACK)
    return dd.CoupledDrive(
        chassis=chassis, right=wheel, rolling_resistance=rolling_resistance, gravity=gravity
    )


def _circle_fit(points: Array) -> tuple[float, float, float]:
    """Least-squares circle (Kåsa): centre (a, b) and radius of 2-D ``points``."""
    x, y = points[:, 0], points[:, 1]
    design = np.column_stack([2 * x, 2 * y, np.ones_like(x)])
    (a, b, c), *_ = np.linalg.lstsq(design, x * x + y * y, rcond=None)
    return float(a), float(b), float(math.sqrt(c + a * a + b * b))


class _Plotter:
    """Writes PNGs through :mod:`diffdrive.plot` when matplotlib is there."""

    def __init__(self, out_dir: Path | None) -> None:
        self.out_dir = out_dir
        self.written: list[Path] = []
        self.enabled = out_dir is not None and matplotlib_available()

    def path(self, name: str) -> Path | None:
        if not self.enabled or self.out_dir is None:
            return None
        target = self.out_dir / name
        self.written.append(target)
        return target


def _motor(rng: np.random.Generator, plot: _Plotter, values: dict[str, float]) -> list[Row]:
    truth = dd.DcMotor.illustrative_soccer().first_order()
    # A square-wave log, sampled every 1-2 ms (uneven), over about 8 time constants.
    tau = truth.time_constant
    steps = 600
    dts = tau / 60.0 * (1.0 + rng.random(steps - 1))
    times = np.concatenate([[0.0], np.cumsum(dts)])
    voltages = np.where((times // (2.0 * tau)) % 2 == 0, 5.0, -2.0)
    speeds = np.empty(steps)
    speeds[0] = 0.0
    for k in range(steps - 1):
        speeds[k + 1] = truth.step((speeds[k],), (voltages[k],), float(dts[k]), method="exact")[0]
    noise = 0.01 * truth.dc_gain * 5.0
    measured = speeds + rng.normal(0.0, noise, steps)
    fit = dd.identify_motor(times, voltages, measured)

    # The step response alone (from rest, 5 V), its time constant and DC gain.
    step_times = np.linspace(0.0, 6.0 * tau, 200)
    step_measured = truth.step_response(voltage=5.0, time=step_times) + rng.normal(0.0, noise, step_times.size)
    step_fit = dd.fit_step_response(step_times, step_measured, step_voltage=5.0)
    fine = np.linspace(0.0, step_times[-1], 600)
    target = plot.path(PNG_NAMES[0])
    if target is not None:
        from diffdrive import plot as ddplot

        ddplot.plot_step_response(
            step_times,
            step_measured,
            fine,
            step_fit.predict(fine, np.full(fine.size, 5.0)),
            title="Motor step response (5 V) and fitted first-order model",
            path=target,
        )
    values.update(
        k1_true=truth.k1,
        k2_true=truth.k2,
        k1=fit.k1.value,
        k1_se=fit.k1.standard_error,
        k2=fit.k2.value,
        k2_se=fit.k2.standard_error,
        time_constant=step_fit.time_constant.value,
        dc_gain=step_fit.dc_gain.value,
        time_constant_true=truth.time_constant,
        dc_gain_true=truth.dc_gain,
    )
    return [
        Row("motor", "k1 identified", fit.k1.value, "rad/s²/V", f"true {truth.k1:.4g} (±{fit.k1.standard_error:.2g})"),
        Row("motor", "k2 identified", fit.k2.value, "1/s", f"true {truth.k2:.4g} (±{fit.k2.standard_error:.2g})"),
        Row("motor", "step: time constant", step_fit.time_constant.value, "s", f"true {truth.time_constant:.4g}"),
        Row("motor", "step: DC gain", step_fit.dc_gain.value, "rad/s/V", f"true {truth.dc_gain:.4g}"),
    ]


def _pwm(_rng: np.random.Generator, plot: _Plotter, values: dict[str, float]) -> list[Row]:
    drive = dd.PwmMotor(motor=_soccer_motor(viscous_friction=2e-3), supply_voltage=SUPPLY_VOLTAGE)
    command_period = 0.02
    duties = np.array([60.0] * 12 + [-20.0] * 8)
    waveform = dd.SwitchedPwm(command_period=command_period, switching_period=command_period / 8)
    comparison = dd.compare_pwm(drive, waveform, 0.0, duties)
    check = dd.check_pwm(drive, waveform, 0.0, duties)
    bound = 0.05
    best = dd.largest_switching_period(drive, command_period, 0.0, duties, error_bound=bound)
    target = plot.path(PNG_NAMES[1])
    if target is not None:
        from diffdrive import plot as ddplot

        edges = waveform.switched_edges(drive, 0.0, duties)
        ddplot.plot_pwm(
            edges[:, 0],
            edges[:, 1],
            comparison.times,
            comparison.averaged,
            title=f"PWM: T1 = {1e3 * command_period:g} ms, T2 = {1e3 * waveform.switching_period:g} ms",
            path=target,
        )
    values.update(
        pwm_max_error=check.max_error,
        pwm_ripple=check.steady_ripple,
        pwm_bound=bound,
        pwm_best_period=best.switching_period,
        pwm_best_error=best.max_error,
    )
    return [
        Row("pwm", "max error, T2 = T1/8", check.max_error, "rad/s"),
        Row("pwm", "steady ripple, T2 = T1/8", check.steady_ripple, "rad/s"),
        Row("pwm", f"largest T2 with error <= {bound}", 1e3 * best.switching_period, "ms", f"error {best.max_error:.3g} rad/s"),
    ]


def _figure_eight(_rng: np.random.Generator, plot: _Plotter, values: dict[str, float]) -> list[Row]:
    hand = dd.HandPoint(offset=0.05)
    reference = dd.FigureEightReference(
        center=(0.0, 0.0), half_width=0.6, half_height=0.3, angular_rate=0.5, robots=1
    )
    tracker = dd.HandTracker(hand=hand, gain=2.0, reference=reference)
    dt, steps = 0.005, 5000  # two laps of the eight (period 4 pi s)
    states = dd.rollout_closed_loop(dd.Unicycle(), tracker, (0.2, -0.3, 1.0), steps, dt)[0]
    times = dt * np.arange(steps + 1)
    z1, z2 = hand.position(states[:, 0], states[:, 1], states[:, 2])
    wanted = np.array([reference.reference(0, float(t))[0] for t in times])
    error = np.hypot(z1 - wanted[:, 0], z2 - wanted[:, 1])
    inputs = np.array([tracker.control(0, float(t), x) for t, x in zip(times[:-1], states[:-1])])
    target = plot.path(PNG_NAMES[2])
    if target is not None:
        from diffdrive import plot as ddplot

        ddplot.plot_path(states, hand.offset, reference=wanted, title="Hand-point tracking of a figure eight", path=target)
        target = plot.path(PNG_NAMES[3])
        ddplot.plot_time_series(
            times, states, inputs, model=dd.Unicycle(), title="Figure eight: states and inputs", path=target
        )
    final_error = float(error[-1])
    values.update(tracking_initial_error=float(error[0]), tracking_final_error=final_error)
    return [
        Row("hand point", "initial tracking error", float(error[0]), "m"),
        Row("hand point", "tracking error after 2 laps", final_error, "m", "gain K = 2 1/s"),
    ]


def _master_slave(_rng: np.random.Generator, plot: _Plotter, values: dict[str, float]) -> list[Row]:
    ratio = 1.0 / 3.0
    geometry = dd.WheelGeometry(wheel_radius=WHEEL_RADIUS, half_track=HALF_TRACK)
    configuration = dd.MasterSlave(ratio=ratio, geometry=geometry)
    drive = _coupled_drive()
    right_voltage = 4.0
    dt, steps = 1e-3, 15000
    control = np.array([[[right_voltage, configuration.left_voltage(right_voltage)]]])
    states = dd.rollout(drive, np.zeros(5), control, dt, steps=steps)[0]
    omega_r, omega_l = states[-1, 3], states[-1, 4]
    simulated = HALF_TRACK * (omega_r + omega_l) / (omega_r - omega_l)
    closed_form = HALF_TRACK * (1.0 + ratio) / (1.0 - ratio)
    _, _, fitted = _circle_fit(states[-3000:, :2])
    target = plot.path(PNG_NAMES[4])
    if target is not None:
        from diffdrive import plot as ddplot

        ddplot.plot_path(states[::10], title=f"Master-slave circle, e_l = {ratio:.3g} e_r", path=target)
    values.update(
        master_slave_radius=simulated,
        master_slave_fitted_radius=fitted,
        master_slave_closed_form=closed_form,
        master_slave_model_radius=configuration.turning_radius,
    )
    return [
        Row("master-slave", "radius from wheel speeds", simulated, "m", f"b(1+a)/(1-a) = {closed_form:.6g}"),
        Row("master-slave", "radius fitted to the path", fitted, "m"),
    ]


def _uav(_rng: np.random.Generator, plot: _Plotter, values: dict[str, float]) -> list[Row]:
    motor = _soccer_motor(viscous_friction=2e-3)
    speed_map = dd.SpeedMap.from_motor_model(motor, supply_voltage=SUPPLY_VOLTAGE)
    geometry = dd.WheelGeometry(wheel_radius=WHEEL_RADIUS, half_track=HALF_TRACK)
    emulator = dd.UavEmulator(drive=dd.UavDrive(speed_map=speed_map, geometry=geometry), speed_fraction=0.5)
    limits = emulator.limits
    radius = max(0.5, 1.5 * emulator.speed / emulator.max_turn_rate)
    law = dd.OrbitGuidance(
        center=(0.0, 0.0), radius=radius, speed=emulator.speed, convergence_gain=2.0, heading_gain=10.0
    )
    dt, steps = 2e-3, 10000
    states = dd.rollout_closed_loop(dd.Unicycle(), dd.GuidedUav(emulator=emulator, law=law), (-2.0 * radius, radius, 0.0), steps, dt)[0]
    times = dt * np.arange(steps + 1)
    commands = [emulator.command(law.heading_rate(0, float(t), x)) for t, x in zip(times[:-1], states[:-1])]
    duties = np.array([[c["right_duty"], c["left_duty"]] for c in commands], dtype=np.float64)
    clipped = sum(bool(c["turn_rate_clipped"]) for c in commands)
    final_error = abs(law.distance_error(states[-1]))
    circle = radius * np.column_stack([np.cos(np.linspace(0, 2 * np.pi, 200)), np.sin(np.linspace(0, 2 * np.pi, 200))])
    target = plot.path(PNG_NAMES[5])
    if target is not None:
        from diffdrive import plot as ddplot

        ddplot.plot_path(states[::5], reference=circle, title="UAV orbit emulation", path=target)
        target = plot.path(PNG_NAMES[6])
        ddplot.plot_duty_cycles(times, duties, title="UAV emulation: wheel duty cycles", path=target)
    values.update(
        uav_speed=emulator.speed,
        uav_max_turn_rate=emulator.max_turn_rate,
        uav_min_speed=limits.min_speed,
        uav_max_speed=limits.max_speed,
        uav_radius=radius,
        uav_final_distance_error=final_error,
        uav_clipped_steps=float(clipped),
        uav_max_duty=float(np.abs(duties).max()),
    )
    return [
        Row("uav", "speed (fraction 0.5 of max)", emulator.speed, "m/s", f"limits [{limits.min_speed:.3g}, {limits.max_speed:.3g}]"),
        Row("uav", "max turn rate", emulator.max_turn_rate, "rad/s", f"orbit needs v/R = {emulator.speed / radius:.3g}"),
        Row("uav", "distance error after 20 s", final_error, "m", f"R = {radius:.3g} m, {clipped} clipped steps"),
        Row("uav", "largest |duty|", float(np.abs(duties).max()), "%", "limit 100"),
    ]


def _energy(_rng: np.random.Generator, plot: _Plotter, values: dict[str, float]) -> list[Row]:
    motor = dd.DcMotor.illustrative_soccer()
    drive = _coupled_drive(NOTES_ROLLING_RESISTANCE, NOTES_GRAVITY)
    loss = dd.RollingResistance(rolling_resistance=NOTES_ROLLING_RESISTANCE, mass=MASS, gravity=NOTES_GRAVITY)
    battery = dd.Battery(voltage=NOTES_BATTERY[0], capacity_amp_hours=NOTES_BATTERY[1])
    omega = NOTES_SPEED / WHEEL_RADIUS
    cruise = np.array([0.0, 0.0, 0.0, omega, omega])
    hold = drive.voltages_for(cruise, 0.0, 0.0)
    dt = 1e-3

    def mission(initial: Array, control: Array) -> tuple[Array, Array, dd.analysis.TrajectoryEnergy]:
        states = dd.rollout(drive, initial, control[None], dt)[0]
        times = dt * np.arange(len(states), dtype=np.float64)
        energy = dd.trajectory_energy(
            right_motor=motor, left_motor=motor, wheel_radius=WHEEL_RADIUS, loss=loss,
            times=times, states=states, inputs=control,
        )
        return times, states, energy

    # Constant speed: the notes' case (already at 0.3 m/s, voltages that hold it).
    _, _, steady = mission(cruise, np.tile(hold, (10000, 1)))
    steady_life = steady.compare(battery)
    # Start, cruise, stop: 1 s at 5 V, 6 s holding, 3 s coasting at 1 V.
    profile = np.concatenate([np.full((1000, 2), 5.0), np.tile(hold, (6000, 1)), np.full((3000, 2), 1.0)])
    times, states, varying = mission(np.zeros(5), profile)
    varying_life = varying.compare(battery)
    target = plot.path(PNG_NAMES[7])
    if target is not None:
        from diffdrive import plot as ddplot

        # Electrical power of each motor at every step (voltage held over the step,
        # speed at its start), the energy drawn and the battery's state of charge.
        right = dd.wheel_power(motor, profile[:, 0], states[:-1, 3]).electrical
        left = dd.wheel_power(motor, profile[:, 1], states[:-1, 4]).electrical
        power = np.column_stack([right, left])[::10]
        ddplot.plot_energy(
            times[:-1:10],
            power,
            battery_energy=battery.energy_joules,
            reference_power=loss.power(NOTES_SPEED),
            reference_label="notes: μ m g v at 0.3 m/s",
            title="Energy mission: start, cruise (0.3 m/s), coast",
            path=target,
        )
    values.update(
        energy_notes_hours=steady_life.notes.hours,
        energy_rolling_hours=steady_life.rolling_resistance.hours,
        energy_electrical_hours=steady_life.electrical.hours,
        energy_notes_power=steady_life.notes.mean_power,
        energy_electrical_power=steady_life.electrical.mean_power,
        energy_varying_notes_hours=varying_life.notes.hours,
        energy_varying_electrical_hours=varying_life.electrical.hours,
    )
    return [
        Row("energy", "0.3 m/s: notes' mu m g v life", steady_life.notes.hours, "h", f"notes: {NOTES_LIFE_HOURS} h"),
        Row("energy", "0.3 m/s: motors' electrical life", steady_life.electrical.hours, "h", f"{steady_life.electrical.mean_power:.3g} W vs {steady_life.notes.mean_power:.3g} W"),
        Row("energy", "start-cruise-coast: notes' figure", varying_life.notes.hours, "h"),
        Row("energy", "start-cruise-coast: electrical", varying_life.electrical.hours, "h"),
    ]


_STEPS: tuple[tuple[str, Callable[[np.random.Generator, _Plotter, dict[str, float]], list[Row]]], ...] = (
    ("motor step response and identification", _motor),
    ("PWM switched vs averaged", _pwm),
    ("hand-point tracking of a figure eight", _figure_eight),
    ("master-slave circle", _master_slave),
    ("UAV orbit emulation", _uav),
    ("energy vs the notes' battery figure", _energy),
)


def run_demo(
    out_dir: str | os.PathLike[str] | None = "demo-output",
    *,
    seed: int = 2026,
    progress: Callable[[str], None] | None = None,
) -> DemoResult:
    """Run every part of the demo; write the PNGs to ``out_dir`` (created if needed;
    ``None`` for no PNGs). Without matplotlib the PNGs are skipped and
    :attr:`DemoResult.plot_message` says so. ``progress`` receives one line per part.
    """
    folder = None if out_dir is None else Path(out_dir)
    plot = _Plotter(folder)
    message = ""
    if folder is not None:
        if plot.enabled:
            folder.mkdir(parents=True, exist_ok=True)
        else:
            message = (
                "matplotlib is not installed, so no PNGs were written "
                "(pip install 'diffdrive[plot]' to get them)"
            )
    rng = np.random.default_rng(seed)
    values: dict[str, float] = {}
    rows: list[Row] = []
    for index, (name, part) in enumerate(_STEPS, start=1):
        started = time.perf_counter()
        if progress is not None:
            progress(f"[{index}/{len(_STEPS)}] {name} ...")
        rows += part(rng, plot, values)
        if progress is not None:
            progress(f"      done in {time.perf_counter() - started:.2f} s")
    return DemoResult(tuple(rows), values, tuple(plot.written), folder, message)


def format_summary(result: DemoResult) -> str:
    """The summary table as text."""
    lines = [
        "diffdrive demo — illustrative robot-soccer-sized robot (values are illustrative)",
        f"{'part':<13} {'quantity':<36} {'value':>12} {'unit':<9} reference",
        "-" * 96,
    ]
    for row in result.rows:
        lines.append(f"{row.section:<13} {row.quantity:<36} {row.value:>12.6g} {row.unit:<9} {row.reference}")
    return "\n".join(lines)


def main(out_dir: str = "demo-output", *, seed: int = 2026, quiet: bool = False) -> int:
    """Run the demo, print the summary, name the PNGs; the exit status."""
    started = time.perf_counter()
    progress = None if quiet else (lambda line: print(line, file=sys.stderr, flush=True))
    result = run_demo(out_dir, seed=seed, progress=progress)
    print(format_summary(result))
    if result.pngs:
        print(f"\nwrote {len(result.pngs)} PNGs to {result.out_dir}/:")
        for png in result.pngs:
            print(f"  {png.name}")
    elif result.plot_message:
        print(f"\n{result.plot_message}")
    print(f"\ndone in {time.perf_counter() - started:.1f} s")
    return 0
