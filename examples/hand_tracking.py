"""Hand-point tracking (notes §8): four robots on one figure eight, phases spread
evenly, the tracker running inside Rust for the whole batch.

    python examples/hand_tracking.py
"""

import numpy as np

import diffdrive as dd

robots = 4
hand = dd.HandPoint(offset=0.05)
eight = dd.FigureEightReference(center=(0.0, 0.0), half_width=1.0, half_height=0.5, angular_rate=0.4, robots=robots)
tracker = dd.HandTracker(hand=hand, gain=3.0, reference=eight)
initial = np.zeros((robots, 3))  # all start at the origin, facing +x
dt, steps = 0.005, 4000
states = dd.rollout_closed_loop(dd.Unicycle(), tracker, initial, steps, dt, robots=robots)

t_end = steps * dt
for robot in range(robots):
    x, y, psi = states[robot, -1]
    z = np.array(hand.position(x, y, psi))
    wanted = np.array(eight.reference(robot, t_end)[0])
    print(f"robot {robot}: hand-point error after {t_end:.0f} s = {np.linalg.norm(z - wanted):.2e} m")
