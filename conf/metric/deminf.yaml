# Demonstration Information (Hejna et al. 2025): per-step KSG estimate of I(state; action), averaged per demo.
_target_: study.metrics.deminf.DemInf
name: deminf
embedding: vae     # DemInf's own choice, a small VAE per modality; `pca` is the simpler one it is measured against
latent_dim: 4      # a low-dimensional latent: KSG's neighbour counts degrade as the dimension grows
ks: [5, 6, 7]      # DemInf's neighbour orders, averaged: one k alone is noisier
clip: 0.01         # DemInf clips per-sample estimates to their 1st..99th percentiles before averaging
seed: ${seed}      # the VAE's initialisation and minibatches follow the job seed
