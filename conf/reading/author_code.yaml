# @package _global_
# The seed paper's own definitions, read from its author's public LIBERO study of the same seven metrics
# (github.com/aaravbedi/structural-defect-curation, methods/curation_metrics.py). Never fitted.
# Where it departs from that code, and why:
#   - kNN, isolation forest and alignment are fitted there on clean demos, which reads the labels;
#     here they are fitted on the pool itself, as every metric of the study is (label wall);
#   - SPARC zero-pads to 2^(ceil(log2 T) + 4) bins here, 5 T there (the spectral resolution only);
#   - the states are this testbed's 10 state columns, not LIBERO's observation keys.
# The testbed (injectors, gripper, horizon) stays ours: that code describes metrics, not a simulator.
reading:
  name: author_code
  fitted: false
  metrics:
    smoothness: {signal: action_norm}                    # SPARC of ||a_t||, every action column
    entropy: {sign: -1}                                  # minus the mean per-column action std
    length: {kind: action_path}                          # minus the action-space path length
    iforest: {features: abs_action_summary, standardise: true, n_estimators: 100}
    knn: {features: state_action_summary, k: 5}          # state mean/std + |action| summaries
    alignment: {kind: mean_state_cosine}                 # cosine of mean states
    ensemble:                                            # 0.5 smoothness + 0.3 length + 0.2 entropy, raw
      combine: weighted_raw
      members: [smoothness, length, entropy]
      weights: [0.5, 0.3, 0.2]
      member_params:
        smoothness: {signal: action_norm}
        length: {kind: action_path}
        entropy: {sign: -1}
