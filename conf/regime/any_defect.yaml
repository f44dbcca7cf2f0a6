# The dose sweep's oracle pool. The oracle trains on a pool's clean demos only, and which demos are
# clean, and what they hold, depends on the seed and the contamination alone (assign_defects picks the
# defective slots from the rate; every episode is simulated on its own), never on the injector that
# spoils the rest: so the oracle's dose curve is one per rate, swept on this regime and read beside
# every injector's (study.report.robustness.ORACLE_POOL). The injector here only fills the pool.
name: any_defect
injectors: [action_noise]
contamination: 0.4   # the paper's rate; the dose experiment sweeps it
