# Structural error: early release of the block on 40% of the pool.
name: structural
injectors: [early_release]
contamination: 0.4   # the paper's contamination rate
