# One injector alone (truncation) on 40% of the pool: for dose-response and severity sweeps.
name: truncation
injectors: [truncation]
contamination: 0.4   # the paper's rate; the dose experiment sweeps it
