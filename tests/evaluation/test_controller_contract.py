"""One controller contract: TorchScript, a plain torch module and a NumPy callable give the same
results in every runner (stage 1, stage 2, the scenario runner, the mission)."""

from dataclasses import replace

import numpy as np
import pytest
import torch

from asvrl.baselines import LOSCaptureController
from asvrl.envs.twin import Scenario, run_scenario
from asvrl.evaluation import goal_set, run_stage1, run_stage2
from asvrl.integration import NearestEligibleArbiter, run_mission
from asvrl.integration.experiments import e2_mission


def _kinds():
    module = LOSCaptureController()
    scripted = torch.jit.script(LOSCaptureController())

    def numpy_controller(obs: np.ndarray) -> np.ndarray:  # one observation [8] -> [2], NumPy only
        with torch.no_grad():
            return module(torch.from_numpy(np.asarray(obs, np.float32)).view(1, 8)).view(2).numpy().copy()

    return {"torchscript": scripted, "module": module, "numpy": numpy_controller}


@pytest.fixture(scope="module")
def results():
    goals = goal_set((3.0,), (-30.0, 30.0))
    mission = replace(e2_mission("small"), time_limit_s=20.0)
    out = {}
    for name, c in _kinds().items():
        out[name] = {
            "stage1": run_stage1(c, "02-LocDelay", goals).metrics,
            "stage2": run_stage2(c, "02-LocDelay", goals).metrics,
            "scenario": run_scenario(c, Scenario(duration_s=5, goals=[(6.0, 1.0)]))["eta"],
            "mission": run_mission(c, mission, NearestEligibleArbiter()).row(),
        }
    return out


@pytest.mark.parametrize("kind", ["module", "numpy"])
def test_every_kind_of_controller_runs_everywhere_with_the_same_result(results, kind):
    ref, got = results["torchscript"], results[kind]
    for stage in ("stage1", "stage2"):
        assert set(got[stage]) == set(ref[stage])
        for k in ref[stage]:
            torch.testing.assert_close(got[stage][k].double(), ref[stage][k].double(), atol=1e-5, rtol=0, msg=k)
    np.testing.assert_allclose(np.asarray(got["scenario"]), np.asarray(ref["scenario"]), atol=1e-6)
    assert got["mission"] == ref["mission"]
    assert ref["mission"]["captured_autonomous"] >= 1  # it caught bottles: the mission really ran
    assert ref["stage1"]["SR"].mean() == 1.0  # the LOS baseline reaches these goals: a real run
