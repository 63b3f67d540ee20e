"""Bring your own policy: an ONNX model with its own input order, normaliser and output order,
made at test time, as a controller of both stages and a mission."""

import math
from dataclasses import replace

import numpy as np
import pytest
import torch

from asvrl.deploy import ObservationMap, OnnxController
from asvrl.evaluation import run_stage1, run_stage2
from asvrl.evaluation.goals import goal_set
from asvrl.spec.vessel import VesselParams

# a foreign policy's 11-D input: ours reordered, the bearing itself and the goal in the body frame
FOREIGN = ("d", "cos_beta", "sin_beta", "u", "v", "r", "prev_left", "prev_right", "beta", "goal_x", "goal_y")
MEAN = np.array([4.0, 0.5, 0.0, 0.3, 0.0, 0.0, 0.2, 0.2, 0.0, 2.0, 0.0])
STD = np.array([3.0, 0.5, 0.7, 0.3, 0.1, 0.3, 0.4, 0.4, 1.5, 3.0, 3.0])


def _foreign_model(path):
    """tanh(W x + b) * 2 with outputs (right, left): actions in [-2, 2] as some trainers write them."""
    torch.manual_seed(11)
    net = torch.nn.Sequential(torch.nn.Linear(11, 2), torch.nn.Tanh())
    with torch.no_grad():
        net[0].weight.mul_(0.5)

    class Scaled(torch.nn.Module):
        def __init__(self):
            super().__init__()
            self.net = net

        def forward(self, x):
            return 2.0 * self.net(x)

    torch.onnx.export(Scaled().eval(), (torch.zeros(1, 11),), str(path), dynamo=False, input_names=["states"],
                      output_names=["mu"])  # fmt: skip
    w, b = net[0].weight.detach().double().numpy(), net[0].bias.detach().double().numpy()
    return w, b


def _by_hand(obs, w, b):
    """The same policy computed from our observation directly."""
    o = np.asarray(obs, dtype=np.float64)
    beta = math.atan2(o[6], o[5])
    x = np.array([o[7], o[5], o[6], o[2], o[3], o[4], o[0], o[1], beta, o[7] * o[5], o[7] * o[6]])
    x = np.clip((x - MEAN) / STD, -5.0, 5.0)
    right, left = 2.0 * np.tanh(w @ x + b)
    return np.clip([0.5 * left, 0.5 * right], -1, 1)


def test_an_onnx_policy_with_its_own_observation_runs_as_a_controller(tmp_path):
    w, b = _foreign_model(tmp_path / "foreign.onnx")
    omap = ObservationMap(inputs=FOREIGN, mean=tuple(MEAN), std=tuple(STD), clip=5.0, outputs=(1, 0), output_scale=0.5)
    ctrl = OnnxController(tmp_path / "foreign.onnx", omap)
    rng = np.random.default_rng(2)
    for _ in range(200):
        beta = rng.uniform(-math.pi, math.pi)
        obs = np.array([*rng.uniform(-1, 1, 2), *rng.normal(0, 0.4, 3), math.cos(beta), math.sin(beta), rng.uniform(0, 12)])
        np.testing.assert_allclose(ctrl(obs), _by_hand(obs, w, b), atol=1e-5)
    # through both stages, on a chosen vessel (a boat with a weaker right thruster)
    boat = replace(VesselParams(), thrust_gain=(1.0, 0.8))
    goals = goal_set((3.0,), (0.0, 30.0))
    for run in (run_stage1, run_stage2):
        res = run(ctrl, "01-Ideal", goals=goals, time_limit_s=10.0, vessel=boat)
        assert len(res.trials) == 2 and all(np.isfinite(res.metrics["NT"].numpy()))


def test_a_wrong_map_or_model_is_named(tmp_path):
    _foreign_model(tmp_path / "foreign.onnx")
    with pytest.raises(ValueError, match="the model reads 11 inputs, the map gives 8"):
        OnnxController(tmp_path / "foreign.onnx")
    with pytest.raises(ValueError, match=r"unknown input\(s\) \['heading'\]"):
        ObservationMap(inputs=("heading",))
    with pytest.raises(ValueError, match="std must be positive"):
        ObservationMap(inputs=("d",), std=(0.0,))
    (tmp_path / "junk.onnx").write_bytes(b"not a model")
    with pytest.raises(ValueError, match="junk.onnx: not a loadable ONNX model"):
        OnnxController(tmp_path / "junk.onnx")
    with pytest.raises(FileNotFoundError, match="ONNX model not found"):
        OnnxController(tmp_path / "none.onnx")
    assert (ObservationMap().command([np.nan, 0.0]) == 0).all()


def test_our_own_onnx_export_round_trips_through_the_adapter(tmp_path):
    from asvrl.deploy import export_controller, export_onnx
    from asvrl.training import GaussianActor

    torch.manual_seed(4)
    actor = GaussianActor()
    policy = export_controller(actor, tmp_path / "policy.pt")
    ctrl = OnnxController(export_onnx(actor, tmp_path / "p.onnx"))
    obs = np.array([0.2, 0.3, 0.5, 0.0, 0.1, 0.8, 0.6, 5.0])
    np.testing.assert_allclose(ctrl(obs), policy(torch.tensor(obs, dtype=torch.float32)[None])[0].detach().numpy(), atol=1e-5)


def _sb3_model(path):
    import gymnasium as gym
    from stable_baselines3 import PPO

    class Boat(gym.Env):  # the observation and action spaces of this library's policy
        observation_space = gym.spaces.Box(-np.inf, np.inf, (8,), np.float32)
        action_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)

        def reset(self, seed=None, options=None):
            return np.zeros(8, np.float32), {}

        def step(self, action):
            return np.zeros(8, np.float32), 0.0, False, False, {}

    model = PPO("MlpPolicy", Boat(), seed=0, device="cpu")
    with torch.no_grad():  # larger weights than the init, so the clip to the action bounds matters too
        for p_ in model.policy.action_net.parameters():
            p_.mul_(500.0)
        # biases as a trained policy has them (SB3 initialises them to zero): the policy's and the
        # value network's differ, so a rebuild that takes one for the other is seen
        for name, p_ in model.policy.mlp_extractor.named_parameters():
            if name.endswith("bias"):
                p_.copy_(torch.randn_like(p_) * (0.5 if "policy" in name else -2.0))
    model.save(str(path))
    return model


def test_an_sb3_zip_runs_as_a_controller_without_unpickling(tmp_path):
    from asvrl.deploy import SB3Controller

    model = _sb3_model(tmp_path / "ppo_boat.zip")
    ctrl = SB3Controller(tmp_path / "ppo_boat.zip")
    rng = np.random.default_rng(3)
    obs = rng.normal(0, 1, (500, 8)).astype(np.float32)
    want, _ = model.predict(obs, deterministic=True)  # the library's own answer
    got = np.stack([ctrl(o) for o in obs])
    np.testing.assert_allclose(got, want, atol=1e-5)
    assert (np.abs(got) == 1.0).any()  # some actions hit the bounds
    boat = replace(VesselParams(), thrust_gain=(0.9, 1.0))
    for run in (run_stage1, run_stage2):
        res = run(ctrl, "01-Ideal", goals=goal_set((3.0,), (0.0,)), time_limit_s=5.0, vessel=boat)
        assert len(res.trials) == 1
    import zipfile

    with zipfile.ZipFile(tmp_path / "bad.zip", "w") as z:
        z.writestr("data", "{}")
    with pytest.raises(ValueError, match=r"not a Stable-Baselines3 zip \(no \['policy.pth'\]\)"):
        SB3Controller(tmp_path / "bad.zip")
    with pytest.raises(ValueError, match="unknown activation"):
        SB3Controller(tmp_path / "ppo_boat.zip", activation="Nope")


def test_an_rsl_rl_checkpoint_runs_as_a_controller_without_unpickling(tmp_path):
    from rsl_rl.models import MLPModel
    from tensordict import TensorDict

    from asvrl.deploy import RslRlController

    torch.manual_seed(5)
    obs0 = TensorDict({"policy": torch.zeros(1, 8)}, batch_size=[1])
    actor = MLPModel(obs0, {"actor": ["policy"]}, "actor", 2, [32, 32], "elu", True,
                     {"class_name": "rsl_rl.modules.GaussianDistribution", "init_std": 1.0, "std_type": "log"})  # fmt: skip
    actor.train()
    for _ in range(20):  # the empirical normaliser learns a mean and a std, as in training
        actor.obs_normalizer.update(torch.randn(256, 8) * torch.tensor([0.5, 0.5, 0.3, 0.1, 0.4, 0.7, 0.7, 3.0]) + 1.0)
    actor.eval()
    # what OnPolicyRunner.save writes: PPO.save()'s dicts, the iteration and the infos
    torch.save({"actor_state_dict": actor.state_dict(), "critic_state_dict": {}, "optimizer_state_dict": {},
                "iter": 7, "infos": None}, tmp_path / "model_7.pt")  # fmt: skip
    ctrl = RslRlController(tmp_path / "model_7.pt")
    assert ctrl.iteration == 7
    obs = np.random.default_rng(4).normal(0, 1, (300, 8)).astype(np.float32)
    with torch.no_grad():  # the library's own deterministic output
        want = actor(TensorDict({"policy": torch.from_numpy(obs)}, batch_size=[300])).clamp(-1, 1).numpy()
    np.testing.assert_allclose(np.stack([ctrl(o) for o in obs]), want, atol=1e-5)
    boat = replace(VesselParams(), thrust_gain=(1.0, 0.95))
    for run in (run_stage1, run_stage2):
        assert len(run(ctrl, "01-Ideal", goals=goal_set((3.0,), (0.0,)), time_limit_s=5.0, vessel=boat).trials) == 1

    class Evil:
        def __reduce__(self):
            return (print, ("this must never run",))

    torch.save({"actor_state_dict": {}, "x": Evil()}, tmp_path / "evil.pt")
    with pytest.raises(ValueError, match="evil.pt: not a plain rsl_rl checkpoint"):
        RslRlController(tmp_path / "evil.pt")


def _rewrite_zip(src, dst, data=None, state=None):
    import io
    import json
    import zipfile

    with zipfile.ZipFile(src) as z:
        members = {n: z.read(n) for n in z.namelist()}
    if data is not None:
        members["data"] = json.dumps(data(json.loads(members["data"]))).encode()
    if state is not None:
        buf = io.BytesIO()
        torch.save(state(torch.load(io.BytesIO(members["policy.pth"]), weights_only=True)), buf)
        members["policy.pth"] = buf.getvalue()
    with zipfile.ZipFile(dst, "w") as z:
        for n, b in members.items():
            z.writestr(n, b)


def test_foreign_models_that_would_run_silently_wrong_are_refused(tmp_path):
    """An SB3 zip whose bounds have low > high (every action clipped to full astern), a
    one-output action_net (broadcast to both thrusters), an rsl_rl normaliser with a NaN (zero
    thrust for ever), a NaN weight: each refused, naming the file and what is wrong."""
    from rsl_rl.models import MLPModel
    from tensordict import TensorDict

    from asvrl.deploy import RslRlController, SB3Controller

    _sb3_model(tmp_path / "ok.zip")

    def swap_bounds(d):
        d["action_space"]["low"], d["action_space"]["high"] = [1.0, 1.0], [-1.0, -1.0]
        return d

    _rewrite_zip(tmp_path / "ok.zip", tmp_path / "swapped.zip", data=swap_bounds)
    with pytest.raises(ValueError, match=r"swapped.zip: the action bounds must be finite with low < high"):
        SB3Controller(tmp_path / "swapped.zip")

    def one_output(sd):
        sd["action_net.weight"], sd["action_net.bias"] = sd["action_net.weight"][:1], sd["action_net.bias"][:1]
        return sd

    def one_bound(d):
        d["action_space"]["low"], d["action_space"]["high"] = [-1.0], [1.0]
        return d

    _rewrite_zip(tmp_path / "ok.zip", tmp_path / "one.zip", data=one_bound, state=one_output)
    with pytest.raises(ValueError, match=r"one.zip: the model writes 1 output\(s\)"):
        SB3Controller(tmp_path / "one.zip")

    def nan_weight(sd):
        sd["mlp_extractor.policy_net.0.weight"][0, 0] = float("nan")
        return sd

    _rewrite_zip(tmp_path / "ok.zip", tmp_path / "nan.zip", state=nan_weight)
    with pytest.raises(ValueError, match=r"nan.zip: mlp_extractor.policy_net.0.weight holds non-finite"):
        SB3Controller(tmp_path / "nan.zip")
    _rewrite_zip(tmp_path / "ok.zip", tmp_path / "nodata.zip", data=lambda d: [1, 2])
    with pytest.raises(ValueError, match="not a mapping"):
        SB3Controller(tmp_path / "nodata.zip")

    obs0 = TensorDict({"policy": torch.zeros(1, 8)}, batch_size=[1])
    actor = MLPModel(obs0, {"actor": ["policy"]}, "actor", 2, [16], "elu", True,
                     {"class_name": "rsl_rl.modules.GaussianDistribution", "init_std": 1.0, "std_type": "log"})  # fmt: skip
    sd = {k: v.clone() for k, v in actor.state_dict().items()}
    sd["obs_normalizer._mean"].view(-1)[3] = float("nan")
    torch.save({"actor_state_dict": sd, "iter": 1}, tmp_path / "model_1.pt")
    with pytest.raises(ValueError, match=r"model_1.pt: obs_normalizer._mean holds non-finite"):
        RslRlController(tmp_path / "model_1.pt")
    sd = {k: v for k, v in actor.state_dict().items() if k != "obs_normalizer._std"}
    torch.save({"actor_state_dict": sd, "iter": 1}, tmp_path / "model_2.pt")
    with pytest.raises(ValueError, match="a mean or a std, not both"):
        RslRlController(tmp_path / "model_2.pt")
    torch.save({"actor_state_dict": {"mlp.x.weight": torch.zeros(2, 8)}, "iter": 1}, tmp_path / "model_3.pt")
    with pytest.raises(ValueError, match="unexpected mlp"):
        RslRlController(tmp_path / "model_3.pt")


@pytest.mark.parametrize("kwargs,match", [
    ({"inputs": "u"}, "inputs must be a list of field names"),
    ({"inputs": ("u", 3)}, "inputs must be a list of field names"),
    ({"outputs": "01"}, "outputs must be two different indices"),
    ({"outputs": (0, 0)}, "outputs must be two different indices"),
    ({"outputs": (0, -1)}, "outputs must be two different indices"),
    ({"scale": "12345678"}, "scale must be 8 finite numbers"),
    ({"mean": ("a",) * 8}, "mean must be 8 finite numbers"),
    ({"clip": "5"}, "clip must be a positive number"),
    ({"output_scale": float("nan")}, "output_scale must be a positive number"),
])  # fmt: skip
def test_a_malformed_observation_map_is_named(kwargs, match):
    from asvrl.deploy import ObservationMap

    with pytest.raises(ValueError, match=match):
        ObservationMap(**kwargs)


def test_the_map_scales_first_then_normalises_then_clips_by_hand():
    from asvrl.deploy import ObservationMap

    m = ObservationMap(inputs=("u", "d", "beta"), scale=(2.0, 0.5, 1.0), mean=(1.0, 1.0, 0.0), std=(0.5, 2.0, 1.0), clip=1.5)
    obs = np.array([0.1, -0.2, 0.8, 0.0, 0.0, 0.0, 1.0, 6.0])  # beta = +90 deg
    # u: (0.8 * 2 - 1) / 0.5 = 1.2; d: (6 * 0.5 - 1) / 2 = 1.0; beta: pi / 2 = 1.5708 -> clipped to 1.5
    np.testing.assert_allclose(m.model_input(obs), [1.2, 1.0, 1.5], rtol=1e-6)


class _RlGamesReference(torch.nn.Module):
    """rl_games' continuous A2C model as its state dict lays it out (``ModelA2CContinuousLogStd``:
    ``a2c_network.{actor_mlp.i, mu, sigma, value}`` and ``running_mean_std.*``), with rl_games'
    player arithmetic written out here as a second implementation to compare against."""

    def __init__(self, width=8, units=(32, 16), act=torch.nn.ELU):
        super().__init__()
        self.a2c_network = torch.nn.Module()
        layers, n = [], width
        for u in units:
            layers += [torch.nn.Linear(n, u), act()]
            n = u
        self.a2c_network.actor_mlp = torch.nn.Sequential(*layers)
        self.a2c_network.mu = torch.nn.Linear(n, 2)
        self.a2c_network.sigma = torch.nn.Parameter(torch.zeros(2))
        self.a2c_network.value = torch.nn.Linear(n, 1)
        self.running_mean_std = torch.nn.Module()
        self.running_mean_std.register_buffer("running_mean", torch.linspace(-0.5, 3.0, width, dtype=torch.float64))
        self.running_mean_std.register_buffer("running_var", torch.linspace(0.05, 4.0, width, dtype=torch.float64))
        self.running_mean_std.register_buffer("count", torch.tensor(4096.0, dtype=torch.float64))

    def act(self, obs, low=-1.0, high=1.0, mu_act=lambda x: x):
        rms = self.running_mean_std
        y = (obs - rms.running_mean.float()) / torch.sqrt(rms.running_var.float() + 1e-5)
        mu = mu_act(self.a2c_network.mu(self.a2c_network.actor_mlp(torch.clamp(y, -5.0, 5.0))))
        return torch.clamp(mu, -1.0, 1.0) * (high - low) / 2 + (high + low) / 2


def test_an_rl_games_checkpoint_runs_as_a_controller_and_through_load_policy(tmp_path):
    from asvrl.deploy import RlGamesController, load_policy

    torch.manual_seed(3)
    ref = _RlGamesReference()
    with torch.no_grad():
        ref.a2c_network.mu.weight.mul_(4.0)  # saturating outputs, so the clamp is exercised too
    opt = torch.optim.Adam(ref.parameters())
    # what rl_games' torch_ext.save_checkpoint writes (the NumPy scalar is why a plain weights_only load fails)
    torch.save({"model": ref.state_dict(), "epoch": 12, "frame": 98304, "optimizer": opt.state_dict(),
                "last_mean_rewards": np.float32(231.5), "env_state": None}, tmp_path / "ASV_Capture.pth")  # fmt: skip
    obs = np.random.default_rng(8).normal(0, 1, (200, 8)).astype(np.float32) * 3
    with torch.no_grad():
        want = ref.act(torch.from_numpy(obs)).numpy()
    ctrl = load_policy(tmp_path / "ASV_Capture.pth")
    assert isinstance(ctrl, RlGamesController) and (ctrl.epoch, ctrl.frame) == (12, 98304)
    got = np.stack([ctrl(o) for o in obs])
    np.testing.assert_allclose(got, want, atol=1e-5)
    assert (np.abs(got) == 1.0).any() and (np.abs(got) < 1.0).any()

    # tanh layers, a tanh mu and a [0, 2] action range; the normaliser beside the model (older files)
    ref2 = _RlGamesReference(units=(16,), act=torch.nn.Tanh)
    sd = ref2.state_dict()
    rms = {k.split(".", 1)[1]: sd.pop(k) for k in list(sd) if k.startswith("running_mean_std.")}
    torch.save({"model": sd, "running_mean_std": rms, "epoch": 1}, tmp_path / "old.pth")
    ctrl2 = RlGamesController(tmp_path / "old.pth", activation="tanh", mu_activation="tanh", action_low=0.0, action_high=2.0)
    with torch.no_grad():
        want2 = ref2.act(torch.from_numpy(obs), 0.0, 2.0, torch.tanh).clamp(-1, 1).numpy()
    np.testing.assert_allclose(np.stack([ctrl2(o) for o in obs]), want2, atol=1e-5)
    assert len(run_stage1(ctrl, "01-Ideal", goals=goal_set((3.0,), (0.0,)), time_limit_s=5.0).trials) == 1

    class Evil:
        def __reduce__(self):
            import os

            return (os.system, ("echo this must never run",))

    torch.save({"model": ref.state_dict(), "x": Evil()}, tmp_path / "evil.pth")
    with pytest.raises(ValueError, match=r"evil.pth: not a plain rl_games checkpoint .*names code to run when loaded \(\w+\.system\)"):
        RlGamesController(tmp_path / "evil.pth")
    with pytest.raises(ValueError, match="is not a policy asvrl can load"):
        load_policy(tmp_path / "evil.pth")
    bad = ref.state_dict()
    bad["running_mean_std.running_var"] = -bad["running_mean_std.running_var"]
    torch.save({"model": bad}, tmp_path / "negvar.pth")
    with pytest.raises(ValueError, match="variances >= 0"):
        RlGamesController(tmp_path / "negvar.pth")
    bad = ref.state_dict()
    bad["a2c_network.mu.bias"] = torch.full((2,), float("nan"))
    torch.save({"model": bad}, tmp_path / "nan.pth")
    with pytest.raises(ValueError, match=r"a2c_network.mu.bias holds non-finite"):
        RlGamesController(tmp_path / "nan.pth")
    bad = ref.state_dict()
    bad["a2c_network.rnn.weight_ih_l0"] = torch.zeros(4, 4)
    torch.save({"model": bad}, tmp_path / "rnn.pth")
    with pytest.raises(ValueError, match=r"the network has \['rnn'\]"):
        RlGamesController(tmp_path / "rnn.pth")
    with pytest.raises(ValueError, match="unknown activation 'Elu'"):
        RlGamesController(tmp_path / "ASV_Capture.pth", activation="Elu")
    with pytest.raises(ValueError, match="the actor reads 8 inputs, the map gives 3"):
        RlGamesController(tmp_path / "ASV_Capture.pth", obs_map=ObservationMap(inputs=("d", "u", "r")))
