# Pick the block up and place it in the goal disc (NumPy) or at the goal (Fetch): each testbed's own
# placement, scripted expert and success test (study/testbed/task.py).
_target_: study.testbed.task.PickPlace
name: pick_place
