"""Deployment: the TorchScript controller (``policy.pt``) and the bundle of controller,
perception and arbitration (``export_bundle``), each loadable without asvrl."""

from asvrl.deploy.bundle import BundleError, export_bundle, load_bundle
from asvrl.deploy.export import DeployedPolicy, export_controller, mean_network_from_spec
from asvrl.deploy.runtime import Heartbeat, OnboardController

__all__ = ["DeployedPolicy", "export_controller", "mean_network_from_spec", "export_bundle", "load_bundle",
           "BundleError", "OnboardController", "Heartbeat"]  # fmt: skip
