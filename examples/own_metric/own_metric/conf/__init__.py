# A package, so that Hydra finds this folder as `hydra.searchpath=[pkg://own_metric.conf]`.
