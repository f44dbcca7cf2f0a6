# Injector parameters (study/data/defects.py). Chosen for physical sense, not fitted.
noise_phi: 0.9                  # AR(1) correlation 0.9 per 50 ms step: drifts of ~0.5 s, like a shaky hand
noise_sigma_translation: 0.002  # 4 cm/s velocity noise: visibly shaky, yet the expert still finishes ~97%
noise_sigma_rotation: 0.01      # 0.2 rad/s wrist wobble
tremor_hz: 6.0                  # essential-tremor band (4-8 Hz), below the 10 Hz Nyquist limit of 20 Hz control
tremor_amplitude: 0.005         # 0.1 m/s peak velocity, ~3 mm peak displacement
truncation_keep: [0.45, 0.55]   # the episode is cut to about half its length
detour_at: 0.5                  # the loop starts halfway through the carry
detour_steps: 6                 # 0.3 s of motion replayed backwards before the expert resumes
release_x: 0.05                 # the gripper opens as the carrying arm crosses x = 5 cm, 10 cm short of the goal:
                                #   the same place in the workspace for every defective demo (systematic)
release_jitter: 0.01            # +-1 cm, so release points cluster rather than coincide
injection: closed_loop           # noise and tremor act on the arm, and the states show it (the paper: "added to
                                #   the actions" of a demo that is then executed); recorded = the log alone is corrupted
release_steps: 0                # the gripper stays open once released: the paper's "commanded open during the carry"
