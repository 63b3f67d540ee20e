"""Every result section of RESULTS.md as data: the commands that regenerate it, what it writes under
``docs/``, the code it depends on, its seeds and its cost on the project's 2-core machine.

Read by ``pipeline.reproduce`` (runs them; ``python recipes/reproduce.py``) and ``pipeline.results`` (renders their
blocks; ``python recipes/results.py``).
Commands are run from the repository root; ``{docs}`` is the docs folder being written (``docs`` by
default) and ``{runs}`` the scratch folder for policies and intermediate runs (``runs/reproduce``).
``needs`` names sections whose ``{runs}`` outputs a section reads (they run first).
"""

from __future__ import annotations

import shlex
from dataclasses import dataclass, field

__all__ = ["Section", "SECTIONS", "section"]

#: what every trained-policy section depends on
_TRAINING = ["asvrl/training", "asvrl/envs", "asvrl/transforms", "asvrl/spec", "asvrl/nn.py"]
#: the flow study's, the hardware in the loop's and the onboard runtime's alone: no other section
#: runs them (tests/test_reproduce.py checks who imports them)
_NO_FLOW, _NO_HIL = ":(exclude)asvrl/evaluation/flow.py", ":(exclude)asvrl/deploy/hil"
_NO_RUNTIME = ":(exclude)asvrl/deploy/runtime.py"
#: the validation suite and its earlier place: run by ``asvrl train --validate`` only (a test checks who imports it)
_NO_VALIDATION = (":(exclude)asvrl/evaluation/validation.py", ":(exclude)asvrl/training/validation.py")
_EVAL = ["asvrl/evaluation", "asvrl/envs", "asvrl/transforms", "asvrl/spec", "asvrl/perception", "asvrl/deploy", _NO_FLOW,
         _NO_HIL, _NO_RUNTIME]  # fmt: skip
_FLOW = [p for p in _EVAL if p != _NO_FLOW] + ["asvrl/evaluation/flow.py"]


@dataclass(frozen=True)
class Section:
    """One result section.

    Attributes:
        name: the id (``--only NAME``; the RESULTS.md block is ``<!-- generated: NAME -->``).
        title: the RESULTS.md heading it belongs to.
        commands: shell commands, run in order from the repository root (``{docs}``, ``{runs}``).
        files: what it writes, relative to the docs folder.
        provenance: its ``provenance.yaml``, relative to the docs folder.
        depends_on: the code whose change makes its data stale (paths in the repository).
        seeds: the seeds it uses (empty: deterministic or timing only).
        est_s: wall time on the 2-core machine [s] (the progress bar's ETA).
        needs: sections whose ``{runs}`` outputs it reads.
        deterministic: its data files come out bit for bit on a rerun (else: timings or threads).
        blocks: the RESULTS.md blocks rendered from its data (default: its name).
    """

    name: str
    title: str
    commands: tuple[str, ...]
    files: tuple[str, ...]
    provenance: str
    depends_on: tuple[str, ...]
    seeds: tuple[int, ...] = ()
    est_s: float = 60.0
    needs: tuple[str, ...] = ()
    deterministic: bool = False
    config: dict = field(default_factory=dict)
    blocks: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if not self.blocks:
            object.__setattr__(self, "blocks", (self.name,))


#: the 12 conditions that evaluate the rate-limited policy, and the twin variants of the gap-direction study
_RL_CONDITIONS = ("01-Ideal", "02-LocDelay", "05-ThrLoE10", "06-ThrLoE30", "07-ThrLoE50", "08-DynPert", "09-DynPertStr",
                  "10-PNoise05px", "11-PNoise25px", "12-PNoise50px", "13-CombPert", "14-CombPertStr")
_GAP_VARIANTS = ("stage 1", "stage 2 (default twin)", "stage 2, calm water (no weather)",
                 "stage 2, MCU ticking at 10 Hz with the commands (stage 1's limiter)", "stage 2, calm water, MCU at 10 Hz",
                 "stage 2, calm water, MCU at 10 Hz, no sensor errors")

_S = [
    Section("stage-gap", "The twin, made consistent with the identified boat",
            ("python recipes/stage_gap.py --out {docs}/stage_gap.csv --step-responses {docs}/step_responses.csv",),
            ("stage_gap.csv", "step_responses.csv"), "stage_gap.provenance.yaml",
            ("asvrl/envs", "asvrl/spec", "recipes/stage_gap.py"), (0, 1, 2), 90, deterministic=True),
    Section("sysid", "System identification from logs",
            ("python recipes/sysid_validation.py --out {docs}/sysid",
             "python recipes/sysid_validation.py --out {docs}/sysid_weather --weather"),
            ("sysid/sysid_parameters.csv", "sysid/sysid_prediction_error.csv", "sysid_weather/sysid_parameters.csv",
             "sysid_weather/sysid_prediction_error.csv"), "sysid/provenance.yaml",
            ("asvrl/sysid", "asvrl/envs", "asvrl/spec", "recipes/sysid_validation.py"), (0,), 240,
            blocks=("readme-sysid", "sysid-parameters", "sysid-prediction", "sysid-findings")),
    Section("projection-error", "Perception",
            ("python recipes/projection_error.py --out {docs}/projection",),
            ("projection/projection_error.csv", "projection/projection_error_twin.csv", "projection/projection_error.png"),
            "projection/provenance.yaml", ("asvrl/perception", "asvrl/envs/twin", "recipes/projection_error.py"),
            (), 60, deterministic=True, blocks=("readme-pitch", "projection")),
    Section("paper-run", "Training (PPO, the paper's hyperparameters)",
            ("python -m asvrl train --preset paper --seed 0 --no-progress --out {docs}/paper_run",),
            ("paper_run/summary.json", "paper_run/train_log.csv", "paper_run/goal_progress.csv", "paper_run/goals.csv",
             "paper_run/learning_curve.png", "paper_run/policy.pt"), "paper_run/provenance.yaml",
            _TRAINING, (0,), 600, blocks=("paper-run", "readme-paper-run")),
    Section("sweep", "Robustness ablation: 14 conditions x 15 goals, both stages, five seeds",
            ("python recipes/sweep.py --config docs/sweep_results.yaml --out {runs}/sweep_results",
             "python recipes/baseline_ablation.py --out {runs}/baseline --sweep {runs}/sweep_results "
             "--report {docs}/sweep_report.md --summary {docs}/sweep_summary.csv",
             "python recipes/sweep_figures.py {runs}/sweep_results --out {docs}/figures --summary "
             "{docs}/sweep_summary.csv --gap-table {docs}/gap_table.md --trials {docs}/sweep_trials.csv "
             "--rows {docs}/sweep_rows.csv.gz"),
            ("sweep_summary.csv", "sweep_report.md", "gap_table.md", "sweep_trials.csv", "sweep_rows.csv.gz",
             "figures/sweep_metrics.png", "figures/sweep_learning_curves.png"), "sweep_provenance.yaml",
            (*_TRAINING, *_EVAL, "asvrl/sweep", "asvrl/baselines.py", "docs/sweep_results.yaml"), (0, 1, 2, 3, 4),
            15 * 400 + 1200, blocks=("sweep", "gap-table", "sweep-trials", "field-row", "sweep-findings", "readme-ablation", "pd-path")),
    Section("norate-study", "The 03/04 study", (
        "python recipes/twin_study.py --group no_rate_limit {runs}/sweep_results/trials/no_rate_limit-seed*/policy.pt "
        "--group paper_dr {runs}/sweep_results/trials/no_rate_limit_paperdr-seed*/policy.pt --out {docs}/norate_study",),
            ("norate_study/rows.csv", "norate_study/table.md"), "norate_study/provenance.yaml",
            (*_EVAL, "recipes/twin_study.py"), (0, 1, 2, 3, 4), 900, needs=("sweep",),
            blocks=("norate-study", "norate-reading")),
    Section("norate-trainer", "The trainer itself: rsl_rl's PPO on the same stack",
            ("python recipes/norate_trainer.py --trainer rsl_rl --seeds 0 1 --out {docs}/norate_trainer",
             "python recipes/norate_trainer.py --trainer asvrl --seeds 0 1 --out {docs}/norate_trainer"),
            ("norate_trainer/rows.csv",), "norate_trainer/provenance.yaml",
            (*_TRAINING, *_EVAL, "benchmarks/time_to_policy.py", "benchmarks/train_vs_rsl_rl.py",
             "recipes/norate_trainer.py"), (0, 1), 800, blocks=("norate-trainer", "norate-trainer-reading")),
    Section("norate-screen", "The authors' training as it ran: candidates 2-5",
            # 19 trainings, two at a time (one thread each), ~1.8 h: they accumulate in {runs}/norate_screen, so
            # an interrupted section resumes per (candidate, seed); each command copies the rows and policies into docs
            ("python recipes/norate_screen.py --candidates baseline 200-its old-thrust as-ran rescale cog-walk heading "
             "speed-min-0 --seeds 0 1 --threads 1 --processes 2 --work {runs}/norate_screen --out {docs}/norate_screen",
             "python recipes/norate_screen.py --candidates old-thrust --seeds 2 3 4 --threads 1 --processes 2 "
             "--work {runs}/norate_screen --out {docs}/norate_screen"),
            ("norate_screen/rows.csv",), "norate_screen/provenance.yaml",
            (*_TRAINING, *_EVAL, "benchmarks/time_to_policy.py", "recipes/norate_trainer.py",
             "recipes/norate_screen.py"), (0, 1), 6600, blocks=("norate-screen", "norate-screen-reading")),
    Section("norate-long", "Training longer (300 iterations, one seed)", (
        "python -m asvrl train --condition train-authors-norate --iterations 300 --seed 0 --out {runs}/norate_long",
        "python recipes/twin_study.py --group norate_300it {runs}/norate_long/policy.pt --variants 'stage 1' "
        "'stage 2 (default twin)' 'stage 2, white sensor noise (pre-issue-11 model)' --out {docs}/norate_long_study"),
            ("norate_long_study/rows.csv", "norate_long_study/table.md"), "norate_long_study/provenance.yaml",
            (*_TRAINING, *_EVAL, "recipes/twin_study.py"), (0,), 700),
    Section("gap-direction", "The direction of the sim-to-real ER gap", (
        "python -m asvrl train --preset fast --seeds 0 1 2 --threads 1 --no-progress --out {runs}/fast_rl",
        "python recipes/twin_study.py --group rate_limited_fast {runs}/fast_rl/seed0/policy.pt "
        "{runs}/fast_rl/seed1/policy.pt {runs}/fast_rl/seed2/policy.pt --conditions " + " ".join(_RL_CONDITIONS)
        + " --variants " + " ".join(shlex.quote(v) for v in _GAP_VARIANTS) + " --workers 1 --out {docs}/gap_direction/rate_limited",
        "python recipes/twin_study.py --group no_rate_limit {docs}/norate_screen/policies/baseline-seed0.pt "
        "{docs}/norate_screen/policies/baseline-seed1.pt --conditions 03-NoRateLim 04-LDandNRL --variants "
        + " ".join(shlex.quote(v) for v in _GAP_VARIANTS) + " --workers 1 --out {docs}/gap_direction/no_rate_limit"),
            ("gap_direction/rate_limited/rows.csv", "gap_direction/no_rate_limit/rows.csv"),
            "gap_direction/provenance.yaml", (*_TRAINING, *_EVAL, "recipes/twin_study.py"), (0, 1, 2), 1500,
            needs=("norate-screen",), blocks=("gap-direction", "gap-direction-reading")),
    Section("twin-sensitivity", "The twin's sensitivity to its models", (
        "python recipes/twin_study.py --group rate_limited {runs}/sweep_results/trials/rate_limited-seed*/policy.pt "
        "--conditions 01-Ideal --out {docs}/twin_sensitivity",),
            ("twin_sensitivity/rows.csv", "twin_sensitivity/table.md"), "twin_sensitivity/provenance.yaml",
            (*_EVAL, "recipes/twin_study.py"), (0, 1, 2, 3, 4), 300, needs=("sweep",),
            blocks=("twin-sensitivity", "readme-twin")),
    Section("search-and-capture", "Search and capture", (
        "python recipes/sweep.py --config docs/sac_policies.yaml --out {runs}/sweep_results",
        "python recipes/search_and_capture.py --policy {runs}/sweep_results/trials/rate_limited-seed*/policy.pt "
        "--experiment E1 cluster drift --arbiter paper tracking tour --seeds 0 1 2 3 4 "
        "--out {docs}/search_and_capture/main --no-progress",
        "python recipes/search_and_capture.py --policy {runs}/sweep_results/trials/rate_limited-seed*/policy.pt "
        "--experiment E2 --arbiter paper tracking tour --seeds 0 --out {docs}/search_and_capture/e2 --no-progress",
        "python recipes/search_and_capture.py --policy {runs}/sweep_results/trials/rate_limited-seed*/policy.pt "
        "--experiment E3 --arbiter paper tracking tour --seeds 0 --out {docs}/search_and_capture/e3 --no-progress",
        "python recipes/search_and_capture.py --render {docs}/search_and_capture/main/runs.csv "
        "{docs}/search_and_capture/e2/runs.csv {docs}/search_and_capture/e3/runs.csv --out {docs}/search_and_capture"),
            ("search_and_capture/main/runs.csv", "search_and_capture/e2/runs.csv", "search_and_capture/e3/runs.csv",
             "search_and_capture/e3/perception.csv", "search_and_capture/summary.csv", "search_and_capture/table.md"),
            "search_and_capture/provenance.yaml", ("asvrl/integration", "asvrl/perception", *_EVAL),
            (0, 1, 2, 3, 4), 5400, needs=("sweep",), blocks=("search-and-capture", "sac-speed", "sac-findings", "sac-perception", "readme-sac")),
    Section("tour-bound", "What collection order alone can buy", (
        "python recipes/tour_bound.py --policy {runs}/sweep_results/trials/rate_limited-seed0/policy.pt "
        "--seeds 0 1 2 3 4 --out {docs}/tour_bound",),
            ("tour_bound/bound.csv", "tour_bound/fit.csv", "tour_bound/report.md"), "tour_bound/provenance.yaml",
            ("asvrl/integration", *_EVAL, "recipes/tour_bound.py"), (0, 1, 2, 3, 4), 900, needs=("sweep",)),
    Section("hil-hostile", "Deployment: the bundle, the onboard runtime, hardware in the loop",
            ("python recipes/hil_hostile.py --out {docs}/hil_hostile.json",), ("hil_hostile.json",),
            "hil_hostile.provenance.yaml", ("asvrl/deploy", "asvrl/integration", "recipes/hil_hostile.py"), (), 420),
    Section("hil", "Deployment: the bundle, the onboard runtime, hardware in the loop", tuple(
        f"python recipes/hil.py --policy {{runs}}/sweep_results/trials/rate_limited-seed{k}/policy.pt --speedup 4 "
        f"--seed {k} --out {{docs}}/hil/seed{k}" for k in range(5)),
            tuple(f"hil/seed{k}/hil.csv" for k in range(5)), "hil/provenance.yaml",
            ("asvrl/deploy", "asvrl/integration", "asvrl/envs/twin", "asvrl/cli/hil.py", "recipes/hil.py"), (0, 1, 2, 3, 4), 5 * 420,
            needs=("sweep",), blocks=("hil", "hil-timing")),
    Section("flow-training", "Water current and wind: the current-trained policies", (
        "python recipes/train_ppo.py --current --iterations 120 --seeds 0 1 2 3 4 --threads 1 --no-progress "
        "--out {docs}/flow/training",),
            ("flow/training/summary.csv",), "flow/training/provenance.yaml", (*_TRAINING, *_EVAL), (0, 1, 2, 3, 4),
            5 * 480, blocks=("flow-training",)),
    Section("flow", "Water current and wind", (
        "python recipes/flow_study.py --group paper {runs}/sweep_results/trials/rate_limited-seed*/policy.pt "
        "--group robust {docs}/flow/training/seed*/policy.pt --no-progress --out {docs}/flow",),
            ("flow/rows.csv", "flow/summary.csv", "flow/report.md", "flow/flow_polar.png"), "flow/provenance.yaml",
            (*_FLOW, "recipes/flow_study.py"), (0, 1, 2, 3, 4), 2700, needs=("sweep", "flow-training"),
            blocks=("flow-named", "flow-grid", "flow-findings", "readme-flow")),
    Section("metric-corrections", "Metric corrections",
            ("python recipes/compare_metric_versions.py --old-commit c50e485 --policy "
             "{runs}/sweep_results/trials/rate_limited-seed0/policy.pt --out {docs}/metric_corrections/table.md",),
            ("metric_corrections/table.md",), "metric_corrections/provenance.yaml",
            ("asvrl/evaluation", _NO_FLOW, "asvrl/envs", "asvrl/transforms", "asvrl/spec", "recipes/compare_metric_versions.py"),
            (0,), 240, needs=("sweep",), deterministic=True),
    Section("flow-ablation", "Water current and wind: what made it work", (
        "python recipes/train_ppo.py --condition train-current-bow --threads 1 --iterations 120 --no-progress "
        "--out {runs}/current_bow",
        "python recipes/train_ppo.py --condition train-current-bow --features los --threads 1 --iterations 120 "
        "--no-progress --out {runs}/current_bow_los",
        "python recipes/flow_study.py --group bow {runs}/current_bow/policy.pt --group bow+los {runs}/current_bow_los/policy.pt "
        "--group course {docs}/flow/training/seed0/policy.pt --named 01-Ideal --stages 1 --no-progress --out {docs}/flow_ablation"),
            ("flow_ablation/rows.csv", "flow_ablation/summary.csv"), "flow_ablation/provenance.yaml",
            (*_TRAINING, *_FLOW, "recipes/flow_study.py"), (0,), 1500, needs=("flow-training",)),
    Section("flow-cost", "Water current and wind: the cost on the hot path",
            ("python benchmarks/flow_step.py --csv {docs}/benchmarks/flow_step.csv",),
            ("benchmarks/flow_step.csv",), "benchmarks/flow_step.provenance.yaml",
            ("asvrl/envs", "asvrl/transforms", "asvrl/spec", "benchmarks/flow_step.py"), (), 120),
    Section("gym-single-env", "The single gymnasium env in every condition",
            ("python benchmarks/env_throughput.py --gym-only --gym-conditions all --csv {docs}/benchmarks/gym_single_env.csv",),
            ("benchmarks/gym_single_env.csv",), "benchmarks/gym_single_env.provenance.yaml",
            ("asvrl/gym_envs", "asvrl/envs", "asvrl/transforms", "benchmarks/env_throughput.py"), (), 150,
            blocks=("gym-single-env", "readme-gym")),
    Section("env-throughput", "Stage-1 env throughput against a raw torch loop",
            ("python benchmarks/env_throughput.py --num-envs 4096 --threads 2 --actions random steer --steps 200 --no-gym "
             "--vec-csv {docs}/benchmarks/env_throughput.csv",),
            ("benchmarks/env_throughput.csv",), "benchmarks/env_throughput.provenance.yaml",
            ("asvrl/envs", "asvrl/transforms", "asvrl/gym_envs", "benchmarks/env_throughput.py"), (), 240),
    Section("performance", "Benchmarks", (
        "python benchmarks/performance_table.py --policy {runs}/sweep_results/trials/rate_limited-seed0/policy.pt "
        "--norate-policy {runs}/sweep_results/trials/no_rate_limit-seed0/policy.pt --csv {docs}/benchmarks/performance.csv",),
            ("benchmarks/performance.csv",), "benchmarks/performance.provenance.yaml",
            ("asvrl/deploy", _NO_HIL, "asvrl/envs", "asvrl/transforms", "asvrl/training", "asvrl/perception", "asvrl/evaluation", _NO_FLOW,
             "asvrl/integration", "benchmarks/performance_table.py", "benchmarks/policy_latency.py",
             "benchmarks/bundle_latency.py", "benchmarks/twin_speed.py", "benchmarks/transform_cost.py",
             "recipes/perception_benchmark.py"), (), 420, needs=("sweep",)),
    Section("gym-ppo", "Gymnasium: a CleanRL-style PPO on make_vec",
            ("python recipes/gym_ppo.py --out {docs}/gym_ppo --num-envs 2048 --iterations 150 --seed 0",),
            ("gym_ppo/train_log.csv",), "gym_ppo/provenance.yaml",
            ("asvrl/gym_envs", "asvrl/envs", "asvrl/transforms", "recipes/gym_ppo.py"), (0,), 240),
    Section("sb3-ppo", "Stable-Baselines3 on the paper's domain randomization",
            ("python recipes/sb3_ppo.py --condition train --total-steps 2000000 --eval-every 500000 --threads 1 "
             "--out {docs}/sb3_ppo",),
            ("sb3_ppo/progress.csv", "sb3_ppo/summary.json"), "sb3_ppo/provenance.yaml",
            ("asvrl/gym_envs", "asvrl/envs", "asvrl/transforms", "asvrl/deploy", _NO_HIL, _NO_RUNTIME, "recipes/sb3_ppo.py"), (0,), 280),
    Section("time-to-policy", "Time to a solving policy",
            ("python benchmarks/time_to_policy.py --trainer asvrl rsl_rl --preset paper --seeds 0 1 2 3 4 "
             "--eval-every 5 --threads 2 --out {docs}/time_to_policy",
             "python benchmarks/time_to_policy.py --trainer asvrl --preset paper --grad-clip per_network "
             "--tag paper-per-network --seeds 0 1 2 3 4 --eval-every 5 --threads 2 --out {docs}/time_to_policy",
             "python benchmarks/time_to_policy.py --trainer asvrl --preset fast --seeds 0 1 2 3 4 --eval-every 10 "
             "--no-stop-at-solve --threads 2 --out {docs}/time_to_policy"),
            ("time_to_policy/runs.csv", "time_to_policy/curves.csv", "time_to_policy/time_to_policy.png"),
            "time_to_policy/provenance.yaml", (*_TRAINING, *_EVAL, "benchmarks/time_to_policy.py",
                                               "benchmarks/train_vs_rsl_rl.py"), (0, 1, 2, 3, 4), 1700,
            blocks=("time-to-policy", "time-to-policy-findings", "readme-time-to-policy")),
    Section("obstacles", "Obstacles (beyond the paper): quays, pontoons, moored boats",
            ("python recipes/obstacle_study.py --seeds 0 1 2 3 4 --threads 2 --work {runs}/obstacles --out {docs}/obstacles",),
            ("obstacles/rows.csv", "obstacles/config.json"), "obstacles/provenance.yaml",
            (*_TRAINING, "asvrl/evaluation", "asvrl/geometry", "asvrl/baselines.py", "asvrl/deploy/export.py",
             "recipes/obstacle_study.py", _NO_FLOW, *_NO_VALIDATION), (0, 1, 2, 3, 4), 2400,
            blocks=("obstacles", "readme-obstacles")),
    Section("obstacles-stage2", "Obstacles (beyond the paper): quays, pontoons, moored boats",
            ("python recipes/obstacle_stage2.py --policies {runs}/obstacles --seeds 0 1 2 3 4 --layouts 8 --threads 1 "
             "--out {docs}/obstacles_stage2",),
            ("obstacles_stage2/rows.csv",), "obstacles_stage2/provenance.yaml",
            (*_TRAINING, "asvrl/evaluation", "asvrl/geometry", "asvrl/baselines.py", "asvrl/deploy/export.py",
             "recipes/obstacle_stage2.py", _NO_FLOW, *_NO_VALIDATION), (0, 1, 2, 3, 4), 1100, needs=("obstacles",)),
    Section("train-vs-rsl-rl", "Per iteration against rsl_rl, each lever in one run",
            ("python benchmarks/train_vs_rsl_rl.py --iterations 30 --eval-every 10 --backward autograd tall "
             "tall-reorder --update-rounds 8 --out {docs}/rsl_bench",),
            ("rsl_bench/summary.csv", "rsl_bench/update_ab.csv"), "rsl_bench/provenance.yaml",
            (*_TRAINING, "benchmarks/train_vs_rsl_rl.py"), (0,), 420, blocks=("train-vs-rsl-rl", "readme-rsl-bench")),
]  # fmt: skip

SECTIONS: dict[str, Section] = {s.name: s for s in _S}


def section(name: str) -> Section:
    """The section of that name (``KeyError`` listing the known ones)."""
    if name not in SECTIONS:
        raise KeyError(f"unknown section {name!r}; known: {list(SECTIONS)}")
    return SECTIONS[name]
