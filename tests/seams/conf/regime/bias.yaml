# A toy injector's regime (tests/seams/toy_injector.py): the seam's test (tests/test_seams.py).
name: bias
injectors: ["tests.seams.toy_injector:Bias"]
contamination: 0.4
