# One injector alone (tremor) on 40% of the pool: for dose-response and severity sweeps.
name: tremor
injectors: [tremor]
contamination: 0.4   # the paper's rate; the dose experiment sweeps it
