# Physical parameters of the pick-and-place simulator (study/sim/env.py).
# `sim=default` is the compliant gripper, the paper-literal instrument's (conf/instrument/); `sim=rigid`
# and `sim=binary` change only the gripper model (conf/sim/rigid.yaml, binary.yaml).
horizon: 100            # 5 s episodes: the expert places by ~step 60, leaving slack for slower policies
dt: 0.05                # 20 Hz control, a common teleoperation logging rate
max_translation: 0.02   # 0.4 m/s end-effector speed limit, a safe tabletop speed
max_rotation: 0.1       # 2 rad/s wrist speed limit
gripper_speed: 0.25     # fingers go fully open -> closed in 4 steps (0.2 s)
contact_closure: 0.75   # the fingers meet the 4 cm block at 75% closure; below it the block slips
gripper: compliant      # the closure is the motor's reading: it follows the command through a held block
gripper_threshold: 0.5  # binary only: a command above half closes the fingers, at or below opens them
grasp_radius: 0.04      # block captured if within 4 cm of the finger centre (10 cm opening, 2 cm block)
object_half_height: 0.02  # 4 cm cube resting on the table
gravity: 9.81           # a released block falls to the table
obs_noise: 0.03         # perception error of the object estimate, as in the paper (sd 3 cm per axis)
goal: [0.15, 0.0]       # fixed goal centre on the table (m)
goal_radius: 0.05       # a 5 cm goal disc: room for the block, not for a drop midway
object_x: [-0.2, -0.05] # block starts on the far side of the table from the goal
object_y: [-0.15, 0.15]
home: [0.0, 0.0, 0.2]   # arm starts 20 cm above the table centre
workspace_low: [-0.3, -0.3, 0.0]  # the arm cannot leave a 60 x 60 x 40 cm box or go below the table
workspace_high: [0.3, 0.3, 0.4]
