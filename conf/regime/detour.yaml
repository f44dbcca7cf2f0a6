# One injector alone (detour) on 40% of the pool: for dose-response and severity sweeps.
name: detour
injectors: [detour]
contamination: 0.4   # the paper's rate; the dose experiment sweeps it
