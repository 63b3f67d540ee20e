"""The command line: every command parses before importing torch, one flag vocabulary, the
commands run (train -> export -> evaluate), and a built wheel carries everything they need."""

import argparse
import subprocess
import sys
from pathlib import Path

import pytest

from asvrl.cli import COMMANDS, build_parser, main

ROOT = Path(__file__).resolve().parents[2]


def _subparsers() -> dict[str, argparse.ArgumentParser]:
    ap = build_parser()
    action = next(a for a in ap._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


def test_the_parsers_import_no_torch_and_every_command_has_help():
    code = ("import sys; from asvrl.cli import build_parser; build_parser(); "
            "heavy = [m for m in ('torch', 'tensordict', 'torchrl', 'ray', 'matplotlib') if m in sys.modules]; "
            "assert not heavy, heavy")  # fmt: skip
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT)
    out = subprocess.run([sys.executable, "-m", "asvrl", "--help"], capture_output=True, text=True, check=True)
    for name in COMMANDS:
        assert name in out.stdout
    script = Path(sys.executable).parent / "asvrl"  # the console script of the installed package
    assert script.is_file()
    out = subprocess.run([str(script), "train", "--help"], capture_output=True, text=True, check=True)
    assert "--num-envs" in out.stdout and "--seeds" in out.stdout


def test_one_flag_vocabulary_in_every_command():
    for name, p in _subparsers().items():
        opts = {o: a for a in p._actions for o in a.option_strings}
        if name != "list":  # every command that writes (list only prints)
            assert "--out" in opts and str(opts["--out"].default).startswith("runs/"), name
        for bad in ("--n", "--sizes", "--num_envs", "--env-count", "--nseeds", "--cpus"):
            assert bad not in opts, (name, bad)
        if "--seeds" in opts:
            assert opts["--seeds"].nargs == "+", f"{name}: --seeds is a list"
        if "--seed" in opts:
            assert opts["--seed"].nargs is None, f"{name}: --seed is one seed"
        for flag in ("--threads", "--num-envs"):
            if flag in opts:
                assert opts[flag].nargs is None and opts[flag].type is not None, (name, flag)
    train = _subparsers()["train"]
    assert {"--seed", "--seeds", "--num-envs", "--threads", "--device", "--out"} <= {o for a in train._actions for o in a.option_strings}


def test_mission_experiments_are_the_librarys():
    from asvrl.cli.mission import EXPERIMENT_NAMES
    from asvrl.integration.experiments import EXPERIMENTS

    assert EXPERIMENT_NAMES == EXPERIMENTS


def test_train_export_evaluate_from_the_command_line(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    from asvrl.evaluation.validation import ValidationCell, ValidationSuite
    from asvrl.spec import save_yaml

    save_yaml(ValidationSuite([ValidationCell("one goal", "02-LocDelay", (3.0,), (0.0,))], every=1), tmp_path / "suite.yaml")
    main(["train", "--num-envs", "64", "--iterations", "2", "--steps-per-env", "8", "--minibatches", "2",
          "--compile", "false", "--eval-every", "0", "--no-progress", "--out", "runs/t", "--seed", "3",
          "--validate", "suite.yaml"])  # fmt: skip
    assert (tmp_path / "runs/t/policy.pt").is_file() and "seed: 3" in (tmp_path / "runs/t/config.yaml").read_text()
    import json

    val = (tmp_path / "runs/t/validation.csv").read_text().splitlines()
    assert val[0].startswith("iteration,cell,goals_reached,SR,mean_NT") and len(val) == 3  # a check after each iteration
    s = json.loads((tmp_path / "runs/t/summary.json").read_text())
    assert s["validated_best_iteration"] in (1, 2) and s["validation_cells"] == 1 and s["validation_s"] > 0
    assert (tmp_path / "runs/t/best_validated_policy.pt").is_file()
    main(["export", "runs/t/checkpoint.pt", "--out", "runs/x", "--onnx"])
    for f in ("policy.pt", "kingfisher_capture.onnx", "bundle/manifest.yaml", "bundle/controller.pt"):
        assert (tmp_path / "runs/x" / f).is_file(), f
    main(["evaluate", "--policy", "runs/x/policy.pt", "--conditions", "01-Ideal", "02-LocDelay", "--stages", "1",
          "--ranges", "3", "--bearings", "0", "30", "--out", "runs/e"])  # fmt: skip
    import csv

    rows = list(csv.DictReader(open(tmp_path / "runs/e/metrics.csv")))
    assert [(r["condition"], float(r["goal_bearing_deg"])) for r in rows] == [
        ("01-Ideal", 0.0), ("01-Ideal", 30.0), ("02-LocDelay", 0.0), ("02-LocDelay", 30.0)]
    summary = list(csv.DictReader(open(tmp_path / "runs/e/summary.csv")))
    assert len(summary) == 2 and {"NT", "NE", "ER", "SR"} <= set(summary[0])
    with pytest.raises(SystemExit) as e:
        main(["evaluate", "--policy", "runs/x/policy.pt", "--ranges", "3"])
    assert e.value.code == 2 and "--ranges and --bearings together" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["train", "--seed", "1", "--seeds", "1", "2"])
    assert "give --seed (one run) or --seeds (several), not both" in capsys.readouterr().err


@pytest.mark.slow
def test_a_built_wheel_installs_and_its_commands_run(tmp_path):
    """The wheel alone (no recipes, no source tree): ``asvrl --help`` and a tiny ``asvrl train`` in a
    fresh venv, the dependencies borrowed from this environment's site-packages."""
    import site
    import sysconfig

    wheels = tmp_path / "wheels"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w", str(wheels),
                    str(ROOT)], check=True, capture_output=True)  # fmt: skip
    (wheel,) = wheels.glob("asvrl-*.whl")
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    py = venv / "bin" / "python"
    fresh_site = subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                                capture_output=True, text=True, check=True).stdout.strip()  # fmt: skip
    deps = [sysconfig.get_paths()["purelib"], *site.getsitepackages()]
    Path(fresh_site, "borrowed_deps.pth").write_text("\n".join(dict.fromkeys(deps)) + "\n")
    subprocess.run([sys.executable, "-m", "pip", "--python", str(py), "install", "--no-deps", "-q", str(wheel)],
                   check=True, capture_output=True)  # fmt: skip
    where = subprocess.run([str(py), "-c", "import asvrl; print(asvrl.__file__)"], capture_output=True, text=True,
                           check=True, cwd=tmp_path).stdout  # fmt: skip
    assert where.startswith(fresh_site), where  # the wheel's copy, not the source tree's
    out = subprocess.run([str(venv / "bin" / "asvrl"), "--help"], capture_output=True, text=True, check=True, cwd=tmp_path)
    assert "reproduce" in out.stdout
    subprocess.run([str(venv / "bin" / "asvrl"), "train", "--num-envs", "32", "--iterations", "1", "--steps-per-env", "8",
                    "--minibatches", "1", "--compile", "false", "--eval-every", "0", "--no-progress", "--threads", "1",
                    "--out", "runs/w"], check=True, capture_output=True, cwd=tmp_path)  # fmt: skip
    assert (tmp_path / "runs/w/policy.pt").is_file() and (tmp_path / "runs/w/goals.csv").is_file()


def test_the_fast_preset_and_flags_on_top_of_it(tmp_path, monkeypatch):
    from asvrl.training.config import PRESETS, PPOConfig, preset

    assert PRESETS["paper"] == {} and preset("paper") == PPOConfig()
    fast = preset("fast")
    assert fast.num_envs * fast.steps_per_env < PPOConfig().num_envs * PPOConfig().steps_per_env  # a smaller batch
    with pytest.raises(ValueError, match="unknown PPO preset 'quick'"):
        preset("quick")
    monkeypatch.chdir(tmp_path)
    main(["train", "--preset", "fast", "--num-envs", "32", "--iterations", "1", "--eval-every", "0", "--no-progress",
          "--out", "runs/f"])  # fmt: skip
    cfg = (tmp_path / "runs/f/config.yaml").read_text()
    assert "num_envs: 32" in cfg and f"steps_per_env: {fast.steps_per_env}" in cfg and f"lr: {fast.lr}" in cfg


def test_a_finished_run_is_never_replaced_without_force(tmp_path, monkeypatch, capsys):
    """``asvrl train --out DIR`` over a finished run, without --resume: refused, every file as it was;
    --force replaces it; --resume and --force together are refused; --out naming a file is refused."""
    monkeypatch.chdir(tmp_path)
    tiny = ["--num-envs", "32", "--iterations", "1", "--steps-per-env", "8", "--minibatches", "2", "--compile", "false",
            "--eval-every", "0", "--no-progress", "--out", "runs/t"]  # fmt: skip
    main(["train", *tiny])
    run = tmp_path / "runs/t"
    before = {f.name: f.read_bytes() for f in run.iterdir() if f.is_file()}
    assert {"checkpoint.pt", "policy.pt", "config.yaml", "train_log.csv"} <= set(before)
    with pytest.raises(SystemExit) as e:
        main(["train", *tiny, "--seed", "4"])
    assert e.value.code == 2 and "holds a run; --resume continues it, --force replaces it" in capsys.readouterr().err
    assert {f.name: f.read_bytes() for f in run.iterdir() if f.is_file()} == before
    with pytest.raises(SystemExit):
        main(["train", *tiny, "--resume", "--force"])
    assert "not both" in capsys.readouterr().err
    main(["train", *tiny, "--seed", "4", "--force"])
    assert "seed: 4" in (run / "config.yaml").read_text()
    (tmp_path / "afile").write_text("x")
    with pytest.raises(SystemExit):
        main(["train", *tiny[:-1], "afile"])
    assert "is a file" in capsys.readouterr().err and (tmp_path / "afile").read_text() == "x"
    (run.parent / "m" / "rate_limited").mkdir(parents=True)
    (run.parent / "m" / "rate_limited" / "policy.pt").write_bytes(b"x")
    with pytest.raises(SystemExit) as e:
        main(["reproduce", "--out", "runs/m"])
    assert e.value.code == 2 and "holds a finished main job" in capsys.readouterr().err


def test_a_bundle_rewritten_over_a_good_one_is_swapped_in_whole(tmp_path):
    """Re-exporting over a good bundle writes beside and swaps: an error mid-write leaves the old
    bundle loadable, byte for byte."""
    import torch

    from asvrl.deploy import export_bundle
    from asvrl.deploy.bundle import load_bundle
    from asvrl.training import GaussianActor

    bundle = export_bundle(GaussianActor(), tmp_path / "bundle")
    before = {f.name: f.read_bytes() for f in bundle.iterdir()}
    bad = torch.nn.Sequential(torch.nn.Linear(8, 2))
    with torch.no_grad():
        bad[0].weight[0, 0] = float("nan")
    with pytest.raises(ValueError, match="non-finite"):
        export_bundle(bad, bundle, onnx=True)  # fails after controller.pt is written
    assert {f.name: f.read_bytes() for f in bundle.iterdir()} == before
    load_bundle(bundle)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bundle"]  # nothing left beside
    export_bundle(GaussianActor(), bundle, onnx=True)
    assert (bundle / "policy.onnx").is_file() and sorted(p.name for p in tmp_path.iterdir()) == ["bundle"]


@pytest.mark.parametrize("argv,expected", [
    (["train", "--config", "missing.yaml"], "No such file or directory: 'missing.yaml'"),
    (["train", "--config", "junk.bin"], "junk.bin"),
    (["evaluate", "--policy", "junk.bin"], "junk.bin is not a policy asvrl can load; expected a TorchScript policy.pt"),
    (["ablation", "--policy", "junk.bin"], "junk.bin is not a policy asvrl can load"),
    (["mission", "--policy", "junk.bin"], "junk.bin is not a policy asvrl can load"),
    (["export", "junk.bin", "--out", "exp"], "junk.bin is not a policy asvrl can load"),
    (["identify", "--prior", "missing.yaml", "--demo", "demo"], "missing.yaml"),
    (["identify", "--window", "0"], "argument --window: expected an integer >= 1, got 0"),
    (["identify", "--stride", "0"], "argument --stride: expected an integer >= 1, got 0"),
    (["identify", "--demo-seconds", "nan"], "argument --demo-seconds: expected a finite number, got nan"),
    (["ablation", "--policy", "junk.bin", "--success-radius", "nan"], "argument --success-radius: expected a finite number"),
    (["hil", "--policy", "junk.bin", "--speedup", "inf"], "argument --speedup: expected a finite number, got inf"),
    (["hil", "--policy", "junk.bin", "--speedup", "1e-9"], "argument --speedup: expected a number in [0.1, 100]"),
    (["hil", "--policy", "junk.bin", "--scenarios", "nope"], "unknown scenario(s) ['nope']"),
    (["reproduce", "--iterations", "0"], "argument --iterations: expected an integer >= 1, got 0"),
    (["train", "--out", "junk.bin"], "--out junk.bin is a file"),
])  # fmt: skip
def test_a_careless_input_is_one_line_and_exit_status_2_with_nothing_written(argv, expected, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "junk.bin").write_bytes(bytes(range(256)) * 4)
    before = sorted(p.name for p in tmp_path.rglob("*"))
    with pytest.raises(SystemExit) as e:
        main(argv)
    err = capsys.readouterr().err.strip()
    assert e.value.code == 2 and "Traceback" not in err
    assert err.splitlines()[-1].startswith(f"asvrl {argv[0]}: error: ") and expected in err.splitlines()[-1], err
    assert all(ln.startswith(("usage:", " ")) for ln in err.splitlines()[:-1])  # argparse's usage, then the one line
    assert sorted(p.name for p in tmp_path.rglob("*")) == before


def test_export_takes_a_policy_pt_as_its_help_says(tmp_path, monkeypatch):
    """``asvrl export runs/x/policy.pt --onnx`` (an example of its own --help) writes the ONNX
    model and the bundle from a TorchScript policy, the same numbers as the policy."""
    import numpy as np
    import onnxruntime as ort
    import torch

    from asvrl.deploy import export_controller
    from asvrl.training import GaussianActor

    monkeypatch.chdir(tmp_path)
    policy = export_controller(GaussianActor(), tmp_path / "runs/x/policy.pt")
    main(["export", "runs/x/policy.pt", "--onnx", "--out", "exp"])
    for f in ("policy.pt", "kingfisher_capture.onnx", "bundle/manifest.yaml"):
        assert (tmp_path / "exp" / f).is_file(), f
    obs = np.random.default_rng(0).normal(0, 1, (1, 8)).astype(np.float32)
    got = ort.InferenceSession(str(tmp_path / "exp/kingfisher_capture.onnx"), providers=["CPUExecutionProvider"]).run(None, {"obs": obs})[0]
    np.testing.assert_allclose(got, policy(torch.from_numpy(obs)).numpy(), atol=1e-5)


def test_version_lists_and_help_read_as_plain_text(capsys):
    import asvrl

    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0 and capsys.readouterr().out.strip() == f"asvrl {asvrl.__version__}"
    main(["list", "conditions"])
    names = [ln.split()[0] for ln in capsys.readouterr().out.splitlines()]
    from asvrl.spec.conditions import CONDITIONS

    assert names == list(CONDITIONS) and "14-CombPertStr" in names
    main(["list", "scenarios"])
    slugs = [ln.split()[0] for ln in capsys.readouterr().out.splitlines()]
    assert "pose-drops-30-pct" in slugs and all(" " not in s and "%" not in s for s in slugs)
    main(["list", "presets"])
    assert capsys.readouterr().out.split()[0] == "paper"
    main(["list", "layouts"])
    assert [ln.split()[0] for ln in capsys.readouterr().out.splitlines()] == ["harbour-basin", "canal", "buoy-field"]
    from asvrl.cli import build_parser

    for name, p in build_parser()._subparsers._group_actions[0].choices.items():
        text = p.format_help()
        assert "``" not in text and ":func:" not in text and ":class:" not in text and ":mod:" not in text, name


def test_a_cuda_device_on_a_cpu_build_is_one_line(tmp_path, monkeypatch, capsys):
    import torch

    if torch.cuda.is_available():
        pytest.skip("this machine has CUDA")
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as e:
        main(["train", "--device", "cuda", "--out", "r"])
    assert e.value.code == 2 and "sees no CUDA device; use --device cpu" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()


def test_evaluate_writes_a_video_per_trial_that_opencv_reads_back(tmp_path, monkeypatch):
    import cv2
    import numpy as np
    import torch

    from asvrl.testing.controllers import HeadingController

    monkeypatch.chdir(tmp_path)
    torch.jit.script(HeadingController()).save(str(tmp_path / "heading.pt"))
    main(["evaluate", "--policy", "heading.pt", "--ranges", "3", "--bearings", "0", "45", "--stages", "1", "--video",
          "--replay", "--no-progress", "--out", "ev"])  # fmt: skip
    replays = sorted((tmp_path / "ev" / "replays").glob("*.png"))
    assert [p.name for p in replays] == ["stage1_01-Ideal_goal00.png", "stage1_01-Ideal_goal01.png"]
    img = cv2.imread(str(replays[0]))
    assert img is not None and img.shape[1] > img.shape[0] > 300  # two panels side by side
    videos = sorted((tmp_path / "ev" / "videos").glob("*.mp4"))
    assert [v.name for v in videos] == ["stage1_01-Ideal_goal00.mp4", "stage1_01-Ideal_goal01.mp4"]
    cap = cv2.VideoCapture(str(videos[0]))
    n, fps = int(cap.get(cv2.CAP_PROP_FRAME_COUNT)), cap.get(cv2.CAP_PROP_FPS)
    ok, first = cap.read()
    assert ok and first.shape == (480, 480, 3) and fps == 10.0 and n > 5
    cap.set(cv2.CAP_PROP_POS_FRAMES, n - 1)
    ok, last = cap.read()
    assert ok and np.abs(first.astype(int) - last.astype(int)).mean() > 0.5  # the boat moved


def test_the_best_check_is_kept_and_the_summary_says_which(tmp_path, monkeypatch):
    """Every --eval-every check scores the 15 goals; best_policy.pt is the best check's policy (most
    goals, then the lowest mean NT, then the smallest largest final distance, the earliest of
    equals), as recomputed here from goal_progress.csv; --early-stop without checks is refused."""
    import csv
    import json

    import torch

    from asvrl.evaluation import paper_goals, run_stage1

    monkeypatch.chdir(tmp_path)
    main(["train", "--num-envs", "64", "--iterations", "4", "--steps-per-env", "16", "--minibatches", "2",
          "--compile", "false", "--eval-every", "1", "--early-stop", "3", "--no-progress", "--out", "r"])  # fmt: skip
    rows = list(csv.DictReader(open(tmp_path / "r" / "goal_progress.csv")))
    assert [int(r["iteration"]) for r in rows] == [1, 2, 3, 4]
    best = max(rows, key=lambda r: (int(r["goals_reached"]), -float(r["mean_NT"]), -float(r["max_final_distance"]),
                                    -int(r["iteration"])))  # fmt: skip
    s = json.loads((tmp_path / "r" / "summary.json").read_text())
    assert s["best_iteration"] == int(best["iteration"]) and s["stopped_early_at"] is None  # 15/15 never reached
    m = run_stage1(torch.jit.load(str(tmp_path / "r" / "best_policy.pt")), "01-Ideal", paper_goals()).metrics
    assert float(m["FD"].max()) == pytest.approx(float(best["max_final_distance"]), rel=1e-5)
    assert float(m["NT"].double().mean()) == pytest.approx(float(best["mean_NT"]), rel=1e-5) == s["best_mean_NT"]
    with pytest.raises(SystemExit):
        main(["train", "--early-stop", "2", "--eval-every", "0", "--out", "r2"])
