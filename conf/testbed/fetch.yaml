# @package _global_
# MuJoCo's Fetch pick-and-place (gymnasium-robotics, study/testbed/fetch/): grasp, slip and drop
# come from contact and friction. The `sim` group does not apply here.
testbed:
  _target_: study.testbed.fetch.FetchTestbed  # the registered class (study/testbed/registry.py)
  name: fetch
  dt: 0.04        # the env's control period (20 MuJoCo substeps of 2 ms): the metrics' sample rate is 25 Hz
  episode_end: horizon  # every demo runs the 60-step horizon; success: stops end_margin steps after the goal is reached
  end_margin: 5         # with episode_end=success: 0.2 s recorded after the block reaches the goal
  options:              # the Fetch testbed's own (study/testbed/fetch/config.py)
    env_id: FetchPickAndPlace-v4  # gymnasium-robotics 1.4.2's newest Fetch pick-and-place: 50 steps of 40 ms
    horizon: 60         # the env's 50-step limit + 10: the expert's slowest clean demo ends ~step 47, a detour
                        #   adds ~12 steps (at 50, 7 of 24 detoured demos ran out of time; at 60, none)
    obs_noise: 0.03     # the NumPy testbed's perception error on the block (sd 3 cm per axis), as the paper's
    max_action: 1.0     # the env's own bound (5 cm of commanded motion per step) when reaching and lifting
    carry_action: 0.4   # the carry at 2 cm per step (0.5 m/s, the NumPy expert's 0.4 m/s): a block let go
                        #   falls near where it was let go, instead of being thrown onto the goal
    gain: 10.0          # expert's proportional gain per unit of action: half the error closed each step
    hover: 0.05         # the expert hovers 5 cm above the block before descending (the block is 5 cm tall)
    tolerance: 0.01     # a reach is done within 1 cm, a fifth of the goal's 5 cm threshold
    grasp_steps: 3      # the fingers close for 3 steps (0.12 s): enough to stop on the 5 cm block
  gripper:              # where its demos record the fingers (checked against the testbed's layout)
    state_column: 3     # the finger closure, 0 open .. 1 closed
    action_column: 3    # the fingers' command
    action_open: 1.0    # +1 opens
    action_closed: -1.0 # -1 closes
defects:
  release_x: 0.3        # goals differ per episode, so the release point is a share of the carry: 30%
  release_jitter: 0.05  # +-5% of the carry, so release points cluster rather than coincide
