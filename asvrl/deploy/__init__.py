"""Deployment: TorchScript export of the trained controller (no dependency on training)."""

from asvrl.deploy.export import DeployedPolicy, export_controller, mean_network_from_state_dict

__all__ = ["DeployedPolicy", "export_controller", "mean_network_from_state_dict"]
