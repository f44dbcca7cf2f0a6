# A generative action-chunk policy (study/learn/flow.py): conditional flow matching on the straight path
# (Lipman et al. 2023; rectified flow, Liu et al. 2023), the action head Diffusion Policy draws by DDPM
# (Chi et al. 2023), here on the default learner's observation and chunk with the paper's MLP as denoiser.
# It samples a mode of its demonstrations instead of averaging them: the paper's mechanism put to the test.
# Options tried and their clean success: docs/decisions.md, "A generative learner".
defaults:
  - chunk
  - _self_

objective: flow       # learn a flow from N(0, I) noise to the action chunk, sampled at inference
flow_target: sample   # the MLP predicts the clean chunk and the velocity follows: 60-64% clean success where velocity gave 0.5-16%
action_steps: 5       # receding horizon, half of each 10-action chunk open loop (Chi et al.: 8 of 16); ensembling would average samples
denoise_steps: 10     # Euler steps from noise to a chunk: 4 lost 5-14 points, 20 gained none; a query costs 10 passes
time_features: 16     # 8 sin/cos pairs of the flow time (1..100 rad): the denoiser tells apart ~1% of the path
steps: 3000           # as the BC learners (training time ~1x theirs): 6000 gained 2-5 points on two seeds for twice the time
