# No defect at all: the dose experiment's contamination-0 anchor, shared by every injector's curve.
name: clean
injectors: []
contamination: 0.0   # a pool of expert demos only
