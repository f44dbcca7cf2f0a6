"""`python -m study.fit`: the reading of the paper's open choices that best matches its detection tables.

The search sees detection only (AUROC against the hidden labels, Tables I-II), never a
downstream number: its inputs are pools and scores, and `study.report.reference.AUROC`.
It is fitted on seeds kept apart (`FIT_SEEDS`) and judged on the study's seeds 0..9.

- `space`: the options searched, per metric and per pool (injectors);
- `tables`: every candidate's AUROC per (regime, seed), computed in-process;
- `search`: the exhaustive choice, the entries no reading reaches, the pairs that conflict;
- `heldout`: each reading's 14 entries on held-out seeds, through the job's own config path.
"""
