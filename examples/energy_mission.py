"""Energy of a mission against the notes' battery figure (notes §4): the notes'
mu m g v estimate, the rolling-resistance work along the path, and what the motors
actually draw (copper losses included).

    python examples/energy_mission.py
"""

import numpy as np

import diffdrive as dd

mu, mass, gravity, radius = 0.5, 2.0, 9.8, 0.03  # the notes' robot, mu and g
motor = dd.DcMotor.illustrative_soccer()
wheel = dd.WheelDrive.from_motor(
    motor, hub_and_wheel_inertia=dd.WheelAssembly.illustrative_soccer().wheel_inertia_without_robot
)
chassis = dd.Chassis(mass=mass, yaw_inertia=0.004, wheel_radius=radius, half_track=0.06)
drive = dd.CoupledDrive(chassis=chassis, right=wheel, rolling_resistance=mu, gravity=gravity)
loss = dd.RollingResistance(rolling_resistance=mu, mass=mass, gravity=gravity)
battery = dd.Battery(voltage=5.0, capacity_amp_hours=1.5)

# Start at 5 V for 1 s, hold 0.3 m/s for 6 s, coast at 1 V for 3 s; 1 ms RK4 steps.
cruise = drive.voltages_for((0.0, 0.0, 0.0, 0.3 / radius, 0.3 / radius), 0.0, 0.0)
inputs = np.concatenate([np.full((1000, 2), 5.0), np.tile(cruise, (6000, 1)), np.full((3000, 2), 1.0)])
dt = 1e-3
states = dd.rollout(drive, np.zeros(5), inputs[None], dt)[0]
times = dt * np.arange(len(states))

energy = dd.trajectory_energy(
    right_motor=motor, left_motor=motor, wheel_radius=radius, loss=loss,
    times=times, states=states, inputs=inputs,
)
life = energy.compare(battery)
print(f"mission: {energy.distance:.2f} m in {energy.duration:.1f} s")
for name, estimate in (("notes: mu m g v", life.notes), ("rolling resistance", life.rolling_resistance),
                       ("motors' electrical draw", life.electrical)):
    print(f"  {name:<24} {estimate.mean_power:6.3f} W  {estimate.hours:6.3f} h")
print(f"copper loss {energy.copper_loss:.1f} J of {energy.drawn:.1f} J drawn")
