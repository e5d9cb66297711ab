# Lesson 01 source (built into notebooks/01_the_robot.ipynb by `realant course build`).
# %% [markdown]
# # Lesson 01 - The robot: its contract, its legs, its parts
#
# One robot, three bodies: the MuJoCo model, the PyBullet model and the physical RealAnt.
# They all speak **one contract**: the same frames, joint order, signs and units. The
# contract lives in one module, `realant_edu.robot`; every other part of the library
# imports its numbers from there. In this lesson you learn that contract by using it:
# you map actions to joint set-points, compute where a foot is (forward kinematics), and
# find how high the robot stands. At the end you read the bill of materials.
#
# **Time:** about 45 minutes. **You need:** nothing but this notebook.

# %%
import math

import matplotlib.pyplot as plt
import numpy as np

from realant_edu import robot
from realant_edu.course import check, written_for

written_for("0.1.0")

# %% [markdown]
# ## 1. Frames and joints
#
# - **World frame**: the floor. x forward, y left, z up, metres.
# - **Body frame**: origin at the torso centre, x forward (between the two front legs),
#   y left, z up.
# - **Joints**, in the order of every action and observation: counter-clockwise from
#   front-left, hip before ankle.
#
# A **hip** angle turns a leg about the body's z axis (positive: counter-clockwise seen
# from above; 0: the leg points straight out along its diagonal). An **ankle** angle tilts
# the leg about the horizontal axis across it (0: flat; positive moves the foot **down**,
# which lifts the body). The same sign means the same motion on every leg: four equal ankle
# commands give a level stand. Mirrored servos are the calibration's problem, never the
# policy's.

# %%
print(robot.describe())
print("legs at", robot.LEG_ANGLES_DEG, "deg in the body frame")

# %% [markdown]
# ## 2. Actions are set-points
#
# The policy outputs an action $a \in [-1, 1]^8$. Each value is a joint **position
# set-point**: $q_\text{target} = \text{mid} + a \cdot \text{half}$, where mid and half are
# the middle and half-width of each joint's range. Hips range over -40..40 deg, ankles
# over -20..90 deg.
#
# **Exercise 01.1.** Write `my_action_to_targets(a)`: set-points in radians for an action
# `a` (an array of 8). Use `robot.JOINT_LOWER` and `robot.JOINT_UPPER` (radians).

# %% solution l01_action_to_targets
def my_action_to_targets(a):
    ### BEGIN SOLUTION
    mid = (robot.JOINT_LOWER + robot.JOINT_UPPER) / 2
    half = (robot.JOINT_UPPER - robot.JOINT_LOWER) / 2
    return mid + np.asarray(a) * half
    ### END SOLUTION

# %%
action_to_targets = check("l01_action_to_targets", my_action_to_targets).or_reference()
print("zero action ->", np.round(np.degrees(action_to_targets(np.zeros(8))), 1), "deg")

# %% test l01_action_to_targets 1
result = check("l01_action_to_targets", my_action_to_targets, quiet=True)
assert result, result.verdict
### BEGIN HIDDEN TESTS
result = check("l01_action_to_targets", my_action_to_targets, seed=1729, quiet=True)
assert result, result.verdict
### END HIDDEN TESTS

# %% [markdown]
# The library's version is `robot.action_to_joint_targets`. Out-of-range actions are
# never passed on: `robot.clip_action` clips them and counts how many it clipped (the env
# reports that count in `info`).

# %%
clipped, n = robot.clip_action(np.array([1.5, 0, 0, 0, 0, 0, 0, -2.0]))
print(clipped, f"({n} values clipped)")

# %% [markdown]
# ## 3. Forward kinematics of a leg
#
# Each leg is two links in a chain, seen in the body frame:
#
# 1. the **hip axis** sits `robot.HIP_AXIS_RADIUS` = 0.079 m from the torso centre, along
#    the leg's diagonal $\varphi$ (45 deg for the front-left leg);
# 2. the **hip link** (0.052 m, `robot.HIP_SEGMENT_LENGTH`) leaves it horizontally in the
#    direction $\psi = \varphi + \text{hip}$;
# 3. the **leg** (0.102 m, `robot.LEG_LENGTH`) leaves the ankle axis in the same
#    direction, tilted down by the ankle angle: horizontal part $L\cos(\text{ankle})$,
#    vertical part $-L\sin(\text{ankle})$.
#
# All joint axes lie in the body frame's z = 0 plane.
#
# **Exercise 01.2.** Write `my_foot_tip(leg, hip, ankle)`: the foot tip of leg `leg`
# (0..3 = fl, bl, br, fr) in the body frame, as an array (x, y, z) in metres, for hip and
# ankle angles in radians. `robot.LEG_ANGLES_DEG[leg]` gives $\varphi$ in degrees.

# %% solution l01_foot_tip
def my_foot_tip(leg, hip, ankle):
    ### BEGIN SOLUTION
    phi = math.radians(robot.LEG_ANGLES_DEG[leg])
    psi = phi + hip
    hip_axis = robot.HIP_AXIS_RADIUS * np.array([math.cos(phi), math.sin(phi), 0.0])
    along = np.array([math.cos(psi), math.sin(psi), 0.0])
    ankle_axis = hip_axis + robot.HIP_SEGMENT_LENGTH * along
    return ankle_axis + robot.LEG_LENGTH * (math.cos(ankle) * along - math.sin(ankle) * np.array([0.0, 0.0, 1.0]))
    ### END SOLUTION

# %%
foot_tip = check("l01_foot_tip", my_foot_tip).or_reference()
print("front-left foot, legs flat:", np.round(foot_tip(0, 0.0, 0.0), 4), "m")

# %% test l01_foot_tip 2
result = check("l01_foot_tip", my_foot_tip, quiet=True)
assert result, result.verdict
### BEGIN HIDDEN TESTS
result = check("l01_foot_tip", my_foot_tip, seed=1729, quiet=True)
assert result, result.verdict
### END HIDDEN TESTS

# %% [markdown]
# The library's `robot.leg_points(q)` does this for all four legs at once and also
# returns the hip and ankle axes: shape (4 legs, 3 points, xyz). The MuJoCo and PyBullet
# models are generated from these same numbers. Here are the legs with the hips swung
# +30 deg (all counter-clockwise) and the ankles down 60 deg.

# %%
q = np.tile([math.radians(30), math.radians(60)], 4)
pts = robot.leg_points(q)
flat = robot.leg_points(np.zeros(8))
fig, (top, side) = plt.subplots(1, 2, figsize=(9, 4))
for k, name in enumerate(robot.LEG_NAMES):
    top.plot(flat[k, :, 0], flat[k, :, 1], ":", color="gray")
    top.plot(pts[k, :, 0], pts[k, :, 1], "o-", lw=3, label=name)
    side.plot(np.hypot(pts[k, :, 0], pts[k, :, 1]), pts[k, :, 2], "o-", lw=3, label=name)
top.set_aspect("equal"); top.set_title("from above (dotted: flat)"); top.set_xlabel("x (m)"); top.set_ylabel("y (m)")
side.set_aspect("equal"); side.set_title("each leg from the side"); side.set_xlabel("distance from centre (m)")
side.set_ylabel("z (m)"); side.legend()
plt.show()

# %% [markdown]
# ## 4. How high does it stand?
#
# Standing level with all four ankles at the same angle, the torso rests on the four foot
# tips: the joint axes are $L \sin(\text{ankle})$ above the floor, and the tracked point
# (the centre of the tag plate's top face, what the camera measures) is
# `robot.TRACKED_POINT_HEIGHT` = 0.0255 m above the joint axes.
#
# **Exercise 01.3.** Write `my_standing_height(ankle)`: the tracked point's height (m)
# for an ankle angle in radians.

# %% solution l01_standing_height
def my_standing_height(ankle):
    ### BEGIN SOLUTION
    return robot.LEG_LENGTH * math.sin(ankle) + robot.TRACKED_POINT_HEIGHT
    ### END SOLUTION

# %%
standing_height = check("l01_standing_height", my_standing_height).or_reference()
angles = np.radians(np.linspace(0, 90, 91))
heights = [standing_height(a) for a in angles]
plt.figure(figsize=(5, 3))
plt.plot(np.degrees(angles), heights)
plt.axhline(0.12, color="k", ls="--", label="stand task's goal, 0.12 m")
plt.axvline(robot.STAND_ANKLE_DEG, color="gray", ls=":", label=f"robot.STAND_ANKLE_DEG = {robot.STAND_ANKLE_DEG:g}")
plt.xlabel("ankle (deg)"); plt.ylabel("tag height (m)"); plt.legend(); plt.show()

# %% test l01_standing_height 1
result = check("l01_standing_height", my_standing_height, quiet=True)
assert result, result.verdict
### BEGIN HIDDEN TESTS
result = check("l01_standing_height", my_standing_height, seed=1729, quiet=True)
assert result, result.verdict
### END HIDDEN TESTS

# %% [markdown]
# ## 5. From joint angles to servo units
#
# On the robot each joint is an AX-12A servo whose position register counts 0..1023 over
# 300 degrees (512 is the centre). A **calibration** says, per joint, which servo ID
# drives it, which register value is the joint's zero, and whether the servo is mounted
# mirrored (direction -1). Lesson 02 talks to the servos; here is the conversion.

# %%
cal = robot.Calibration.default()
q = robot.standing_joint_angles()
units = cal.angles_to_units(q)
print("standing pose in servo units:", units)
print("and back, in degrees:", np.round(np.degrees(cal.units_to_angles(units)), 2))

# %% [markdown]
# ## 6. The bill of materials
#
# The robot costs about 350 euro in parts; most of it is the eight servos. Why the AX-12A?
# Reinforcement learning abuses its actuators: thousands of random, jerky set-points while
# it explores, legs driven against the floor and against each other. The RealAnt authors
# first tried high-torque RC hobby servos and moved to Dynamixels for their longevity in
# testing, owing mostly to **adjustable torque limits** (hard impacts and jerks are reduced),
# **built-in temperature sensors** (overheat protection for motor and electronics) and build
# quality. The AX-12A is the cheap one, and all eight daisy-chain on one three-wire bus. We
# run it at half its torque limit (0.75 N m) to spare it further. The paper names the
# Dynamixel XL430-W250-T as a similarly priced alternative (Protocol 2.0, other frames).

# %%
from realant_edu.parts.bom import format_totals, load_bom

items = load_bom()
print(format_totals(items))
print()
for item in items:
    if item.group == "robot" and item.unit_price:
        print(f"{item.quantity:2d} x {item.item:40s} {item.total:7.2f} {item.currency}")

# %% [markdown]
# ## What next
#
# Lesson 02 builds the bytes that move a servo. The worksheet `worksheets/01_the_robot.md`
# asks a few questions about signs and frames to answer on paper.
