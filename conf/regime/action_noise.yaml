# One injector alone (action_noise) on 40% of the pool: for dose-response and severity sweeps.
name: action_noise
injectors: [action_noise]
contamination: 0.4   # the paper's rate; the dose experiment sweeps it
