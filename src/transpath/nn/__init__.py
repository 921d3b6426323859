"""The networks: the CNN -> transformer -> CNN model (:mod:`~transpath.nn.model`), Neural A*'s
differentiable search (:mod:`~transpath.nn.neural_astar`), weights files
(:mod:`~transpath.nn.weights`, the official ones: :mod:`~transpath.nn.official`) and the
inference engines (:mod:`~transpath.nn.engines`, ONNX export: :mod:`~transpath.nn.onnx`).
Import the modules themselves (torch is imported by them, not here)."""
