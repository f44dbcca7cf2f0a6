# Action spread: mean over action dimensions of the std over time (more spread scores higher).
_target_: study.metrics.entropy.Entropy
name: entropy   # no parameters: the std is taken over each demo's own actions
