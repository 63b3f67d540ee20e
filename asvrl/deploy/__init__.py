"""Deployment: the TorchScript controller (``policy.pt``) and the bundle of controller,
perception and arbitration (``export_bundle``), each loadable without asvrl; the onboard runtime.
Names load on first use (:mod:`asvrl._lazy`): the HIL twin side imports none of torch's export."""

from asvrl._lazy import lazy_exports

__getattr__, __dir__, __all__ = lazy_exports(__name__, {
    "DeployedPolicy": "export", "export_controller": "export", "mean_network_from_spec": "export", "export_onnx": "export",
    "load_policy": "export",
    "export_bundle": "bundle", "load_bundle": "bundle", "BundleError": "bundle", "OnboardController": "runtime",
    "Heartbeat": "runtime", "OnnxController": "adapters", "ObservationMap": "adapters",
    "SB3Controller": "adapters", "RslRlController": "adapters", "RlGamesController": "rl_games",
})  # fmt: skip
