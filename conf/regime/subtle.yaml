# Subtle perturbations: the four injectors in equal shares on 40% of the pool.
name: subtle
injectors: [action_noise, tremor, truncation, detour]
contamination: 0.4   # the paper's contamination rate
