# A generative action-chunk policy (study/learn/flow.py): conditional flow matching on the straight path
# (Lipman et al. 2023; rectified flow, Liu et al. 2023), the action head Diffusion Policy draws by DDPM
# (Chi et al. 2023), here on the default learner's observation and chunk with the paper's MLP as denoiser.
# It samples a mode of its demonstrations instead of averaging them: the paper's mechanism put to the test.
defaults:
  - chunk
  - _self_

objective: flow     # the MLP learns the flow's velocity from noise to the chunk, not the chunk itself
action_steps: 5     # receding horizon, half of each 10-action chunk open loop (Chi et al.: 8 of 16); ensembling would average samples
denoise_steps: 10   # Euler steps from noise to a chunk: a straight-path flow needs few, and a query then costs 10 passes
time_features: 16   # 8 sin/cos pairs of the flow time (1..100 rad): the denoiser tells apart ~1% of the path
flow_target: sample # the MLP predicts the clean chunk, the velocity follows from it: 60% clean success where velocity gave 1% (docs)
