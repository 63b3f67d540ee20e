"""Deployment: the TorchScript controller (``policy.pt``), loadable without asvrl."""

from asvrl.deploy.export import DeployedPolicy, export_controller, mean_network_from_spec

__all__ = ["DeployedPolicy", "export_controller", "mean_network_from_spec"]
