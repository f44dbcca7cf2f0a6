# Subtle perturbations: the four injectors in equal shares on 40% of the pool.
defaults:
  - regime_schema
  - _self_

name: subtle
injectors: [action_noise, tremor, truncation, detour]
contamination: 0.4   # the paper's contamination rate
