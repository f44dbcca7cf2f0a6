"""`hydra/launcher=batched`: our launcher, which trains the policies of a sweep's jobs in stacks."""
