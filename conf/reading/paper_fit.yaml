# @package _global_
# FITTED, written by `python -m study.fit`: the reading (one option per open choice, conf/reading/
# ours.yaml's choices being the first of each) whose detection AUROCs come closest to the paper's
# Tables I-II on the fit seeds [1000, 1001, 1002, 1003, 1004] (scale paper): 9 of 14
# entries within +-0.05 there. It saw detection only: its downstream numbers are
# predictions.
# Held-out residuals (seeds the fit never saw): <outputs>/fit/residuals.csv, notebook 09_readings.
reading:
  name: paper_fit
  fitted: true
  metrics:
    entropy:
      action_columns: [0, 1, 2]
    iforest: {standardise: true, n_estimators: 100}
    knn: {features: state_summary, k: 20}
    alignment: {kind: mean_state_cosine}
    ensemble:
      members: [smoothness, length, entropy]
      weights: [0.5, 0.3, 0.2]
      member_params:
        entropy:
          action_columns: [0, 1, 2]
