# One injector alone (early_release) on 40% of the pool: for dose-response and severity sweeps.
name: early_release
injectors: [early_release]
contamination: 0.4   # the paper's rate; the dose experiment sweeps it
