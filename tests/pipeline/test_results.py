"""RESULTS.md's and the README's generated blocks equal what their renderers make of the data under docs/ (a hand
edit, or a data file changed without re-rendering, fails here), and the renderers by hand."""

import re
import subprocess
from pathlib import Path

import pytest
import yaml

from pipeline import results

ROOT = Path(__file__).resolve().parents[2]


def _without_staleness(text: str) -> str:
    return "\n".join(ln for ln in text.splitlines() if not ln.startswith("**Stale:"))


def test_every_generated_block_is_what_its_data_renders():
    stored = {**results.blocks(results.RESULTS.read_text()), **results.blocks(results.README.read_text())}
    assert set(stored) == set(results.SECTIONS)  # every renderer has its block (RESULTS.md or the README)
    for name, body in stored.items():
        assert _without_staleness(body) == _without_staleness(results.render(name)), f"re-render {name}"


def test_time_to_policy_table_by_hand(tmp_path):
    d = tmp_path / "time_to_policy"
    d.mkdir()
    cols = ["trainer", "config", "seed", "solve_train_s", "solve_env_steps", "s_per_iteration", *(f"s{s}_{k}" for s in (1, 2)
            for k in ("NT", "NE_20Hz", "ER", "SR"))]  # fmt: skip
    vals = [["asvrl", "fast", 0, 20.0, 1000000, 0.2, 2, 30, 0.1, 1, 2, 32, 0.2, 1],
            ["asvrl", "fast", 1, 30.0, 3000000, 0.4, 4, 34, 0.3, 1, 2, 36, 0.4, 0.8],
            ["asvrl", "fast", 2, "", "", 0.3, 3, 32, 0.2, 1, 2, 34, 0.3, 0.9]]  # fmt: skip
    (d / "runs.csv").write_text("\n".join(",".join(map(str, r)) for r in [cols, *vals]) + "\n")
    lines, _ = results.time_to_policy(tmp_path)
    # the worst seeds by hand: ER highest in seed 1 (0.3 / 0.4), SR lowest in seed 0 (a tie at 1.0) / seed 1 (0.8)
    assert lines[2] == ("| asvrl | fast | 2 of 3 | 25.0 (20.0–30.0) | 2.00 M | 0.30 | 3.00 / 32.00 / 0.20 / 1.00 | "
                        "2.00 / 34.00 / 0.30 / 0.90 | 0.30 (seed 1) / 0.40 (seed 1) | 1.00 (seed 0) / 0.80 (seed 1) |")  # fmt: skip


def test_a_section_is_stale_when_its_code_changed_after_its_commit():
    if subprocess.run(["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True).returncode:
        pytest.skip("no git history here")
    head = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    assert results.stale({"commit": head, "depends_on": ["asvrl/spec"]}) is False
    first = subprocess.run(["git", "-C", str(ROOT), "rev-list", "--max-parents=0", "HEAD"], capture_output=True,
                           text=True).stdout.split()  # fmt: skip
    if first and results.stale({"commit": first[0], "depends_on": ["asvrl"]}) is not None:
        assert results.stale({"commit": first[0], "depends_on": ["asvrl"]}) is True
    line = results.provenance_line({"commit": "abc1234", "clean": False, "date": "2026-12-18", "seeds": [0, 1],
                                    "wall_s": 12.0, "machine": {"cores": 2}, "command": "x"})  # fmt: skip
    assert re.fullmatch(r"\*Data: commit `abc1234` \(uncommitted changes\), 2026-12-18, seeds 0, 1, 12 s on 2 cores; `x`\.\*", line)


def test_provenance_records_the_commit_a_run_started_from(tmp_path):
    """A commit made while a section ran is not the one that made its data: the provenance names the
    start commit, and is not clean when a commit during the run changed the section's code."""
    if subprocess.run(["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True).returncode:
        pytest.skip("no git history here")
    first = results._git("rev-list", "--max-parents=0", "HEAD").splitlines()[0]
    head = results._git("rev-parse", "HEAD")
    for since, deps in ((first, ["asvrl"]), (head, ["asvrl"]), (first, ["no/such/path"])):
        p = results.record_provenance(tmp_path / "p.yaml", "x", [0], deps, [], 1.0, since=since)
        rec = yaml.safe_load(p.read_text())
        moved = since != head and results._git("diff", "--name-only", since, head, "--", *deps) != ""
        dirty = results._git("status", "--porcelain", "--untracked-files=no", "--", *deps) != ""
        assert rec["commit"] == since[: len(rec["commit"])] and len(rec["commit"]) >= 7
        assert rec["clean"] is (not moved and not dirty), (since, deps)
    assert moved is False and results._git("diff", "--name-only", first, head, "--", "asvrl") != ""  # both cases ran


def test_env_throughput_table_by_hand(tmp_path):
    d = tmp_path / "benchmarks"
    d.mkdir()
    head = "threads,num_envs,actions,variant,blocks,steps_per_s,x_raw,resets_per_step"
    rows = ["2,4096,random,raw torch loop (eager),10,1000000,1.0,",
            "2,4096,random,\"ASVEnv, native auto-reset\",10,900000,0.9,0.2",
            "2,4096,random,\"train stack, native auto-reset\",10,600000,0.6,0.2",
            "2,4096,random,gymnasium make_vec (01-Ideal),10,300000,0.3,0.2",
            "2,4096,random,torchrl stack (01-Ideal),10,400000,0.4,0.2",
            "2,4096,steer,raw torch loop (eager),10,2000000,1.0,",
            "2,4096,steer,\"ASVEnv, native auto-reset\",10,1600000,0.8,25.0",
            "2,4096,steer,\"train stack, native auto-reset\",10,1000000,0.5,24.9",
            "2,4096,steer,gymnasium make_vec (01-Ideal),10,500000,0.25,24.6",
            "2,4096,steer,torchrl stack (01-Ideal),10,1000000,0.5,24.7"]  # fmt: skip
    (d / "env_throughput.csv").write_text("\n".join([head, *rows]) + "\n")
    lines, prov = results.env_throughput(tmp_path)
    assert lines[0] == "| variant | random: steps/s | random: × raw | steer: steps/s | steer: × raw | target |"
    # 0.9 meets 0.85 at random only, so the target is missed; make_vec / torchrl = 0.75 and 0.50
    assert lines[3] == "| ASVEnv, native auto-reset | 900,000 | 0.90 | 1,600,000 | 0.80 | ≥ 0.85 × ✗ |"
    assert "random 0.75 ×, steer 0.50 ×" in lines[-1] and "random 0.2, steer 24.9" in lines[-1]
    assert prov == d / "env_throughput.provenance.yaml"


def test_performance_table_by_hand(tmp_path):
    d = tmp_path / "benchmarks"
    d.mkdir()
    (d / "performance.csv").write_text("what,measured,unit,same_run,target,met\n"
                                       "policy latency,17.5,µs,the bare MLP 9.0 µs,≤ 15 µs,no\n"
                                       "transform,3.0,%,,,\n")  # fmt: skip
    lines, _ = results.performance(tmp_path)
    assert lines[2:] == ["| policy latency | 17.5 µs | the bare MLP 9.0 µs | ≤ 15 µs | ✗ |", "| transform | 3.0 % |  |  |  |"]


def test_sweep_trials_table_by_hand(tmp_path):
    from asvrl.sweep import write_trial_rows

    (tmp_path / "sweep_trials.csv").write_text("id,variant,seed,train_s,eval_s,reevaluated_s,final_return,pid\n"
                                               "rate_limited-seed0,rate_limited,0,300,50,,12.0,1\n"
                                               "rate_limited-seed1,rate_limited,1,500,70,,14.0,2\n"
                                               "no_rate_limit-seed0,no_rate_limit,0,400,10,,13.0,1\n")  # fmt: skip
    rows = [{"variant": "rate_limited", "seed": float(s), "condition": c, "stage": float(st), "FD": fd}
            for s, fds in ((0, (0.01, 0.02, 0.2)), (1, (0.05, 0.1, 0.12))) for c, st in (("01-Ideal", 1), ("01-Ideal", 2))
            for fd in (fds if st == 1 else (9.0,))]  # fmt: skip
    rows.append({"variant": "no_rate_limit", "seed": 0.0, "condition": "03-NoRateLim", "stage": 1.0, "FD": 0.0})
    write_trial_rows(rows, tmp_path / "sweep_rows.csv.gz")
    lines, _ = results.sweep_trials(tmp_path)
    # returns 12 and 14: mean 13, sample std sqrt(2); stage 2's FD = 9 never counts
    assert lines[2] == "| rate_limited | 2 | 13.00 ± 1.41 | 400 (300–500) | 60 | 2/3, 3/3 | 0.120–0.200 |"
    assert lines[3] == "| no_rate_limit | 1 | 13.00 (one seed) | 400 (400–400) | 10 | – (not evaluated there) | – |"
    # the slowest trial: 500 + 70 s = 9.5 min; 3 trials on 4 nodes: one round
    assert "(9.5 min here" in lines[-1] and "4 nodes ≈ 10 min, 8 nodes ≈ 10 min" in lines[-1]


def test_readme_bullets_by_hand(tmp_path):
    from pipeline import readme as results_readme

    (tmp_path / "benchmarks").mkdir()
    (tmp_path / "benchmarks" / "gym_single_env.csv").write_text(
        "condition,path,steps_per_s,numpy_steps_per_s,ratio\n01-Ideal,plain Python,30000,20000,1.5\n"
        "train,plain Python,12000,20000,0.6\nas-ran,torch stack,900,20000,0.045\n")  # fmt: skip
    (lines, _) = results_readme.gym(tmp_path)
    assert "runs 2 of the 3 registered conditions in plain Python (the rest, as-ran, through" in lines[0]
    assert "at 0.60–1.50 × a plain NumPy loop" in lines[0]
    # the tag: a section without provenance says so on the bullet's last line
    text = results.render("readme-gym", tmp_path)
    assert text.endswith("*(data: no provenance recorded; `python recipes/reproduce.py --list`)*")


def test_readme_ablation_bullet_by_hand(tmp_path):
    from pipeline import readme as results_readme

    vals = {("rate_limited", "01-Ideal"): {"1": (2.0, 32.0, 0.15, 1.0), "2": (2.1, 34.0, 0.25, 1.0)},
            ("rate_limited", "07-ThrLoE50"): {"1": (2.2, 51.0, 0.25, 1.0), "2": (2.3, 53.0, 0.30, 0.9)},
            ("no_rate_limit", "03-NoRateLim"): {"1": (2.0, 40.0, 0.3, 1.0), "2": (2.1, 42.0, 0.4, 1.0)},
            ("los_baseline", "01-Ideal"): {"1": (2.0, 30.0, 0.2, 1.0), "2": (2.0, 30.5, 0.2, 1.0)},
            ("los_baseline", "07-ThrLoE50"): {"1": (3.0, 40.0, 0.2, 0.07), "2": (3.0, 41.0, 0.2, 0.1)}}  # fmt: skip
    lines = ["variant,condition,stage,metric,n_seeds,mean,std,ci95"]
    for (v, c), stages in vals.items():
        for st, ms in stages.items():
            lines += [f"{v},{c},{st},{m},5,{x},0,0" for m, x in zip(("NT", "NE_20Hz", "ER", "SR"), ms)]
    (tmp_path / "sweep_summary.csv").write_text("\n".join(lines) + "\n")
    out, _ = results_readme.ablation(tmp_path)
    # the paper's 01-Ideal: sim NE 32.52; field NT 1.89, NE 32.88, ER 0.18; 07 sim NE 52.2; 03 ER 2.22 / 2.15
    assert "success 1.00 in the 2 rate-limited conditions; NE₂₀ 32.00 in 01-Ideal against the paper's 32.52" in out[0]
    assert "32.0 → 51.0 with loss of effectiveness α = 0 → 0.5 (the paper 32.5 → 52.2)" in out[0]
    assert "NT 2.10 s against 1.89 (11 % off), NE₂₀ 34.0 against 32.9 (3 % off), ER 0.25 rad against 0.18" in out[0]
    assert "success 0.90–1.00; stage 2's ER within 0.10 rad" in out[0]
    assert "ER 0.30 rad in stage 1 and 0.40 in stage 2, against the paper's 2.22 and 2.15" in out[1]
    assert "in 1 of 2 conditions, with NE₂₀ 30.0 against the policy's 32.0" in out[2]
    assert "misses goals in 07-ThrLoE50 (worst 07-ThrLoE50: SR 0.07 in stage 1)" in out[2]


def test_stage_gap_tables_by_hand(tmp_path):
    (tmp_path / "step_responses.csv").write_text("step,model,steady,t63_s\nsurge,a,1.5,1.0\nsurge,b,1.5,1.2\n"
                                                 "yaw rate,a,0.5,0.5\nyaw rate,b,0.75,2.0\n")  # fmt: skip
    (tmp_path / "stage_gap.csv").write_text("twin,max_diff_mean_m,max_diff_min_m,max_diff_max_m,path_m\nfull,0.5,0.25,1,18.5\n")
    lines, _ = results.stage_gap(tmp_path)
    assert lines[2:4] == ["| surge: steady m/s / time to 63 % | 1.500 / 1.0 s | 1.500 / 1.2 s |",
                          "| yaw rate: steady rad/s / time to 63 % | 0.500 / 0.5 s | 0.750 / 2.0 s |"]  # fmt: skip
    assert "turns 50 % faster in steady state than stage 1 and takes 4.0 × as long" in lines[5]
    assert lines[-1] == "| full | 0.500 m (0.250–1.000) | 18.5 m |"


def test_a_block_whose_data_are_not_generated_says_which_file(tmp_path):
    assert results.render("env-throughput", tmp_path).startswith(
        "*Data missing: `benchmarks/env_throughput.csv` is not generated yet")


def test_hil_table_over_policies_by_hand(tmp_path):
    head = ("scenario,mission,speedup,success,time_s,\"outside_[-1,1]\",max_gap_s,gap_p99_s,gaps_over_0.1s,rejections,"
            "dropped_unread,max_thrust_in_window,expected")
    for k, (t, gap, rej) in enumerate(((70.0, 0.3, 2), (80.0, 0.5, 3))):
        d = tmp_path / "hil" / f"seed{k}"
        d.mkdir(parents=True)
        (d / "hil.csv").write_text(f"{head}\nin-process: E2 Small,E2-small,,5/5,{t + 90},,,,,,,,\n"
                                   f"pose burst,E2-small,4.0,{5 - k}/5,{t},0,{gap},0.05,{k},{rej},{2 * k},0.0,zero thrust\n")  # fmt: skip
    from pipeline import deploy as results_deploy

    lines, _ = results_deploy.hil(tmp_path)
    assert lines[2] == "| in-process: E2 Small |  | 5/5, 5/5 | 165.0 ± 7.1 |  |  |  |  |  |  |  |  |"
    assert lines[3] == "| pose burst | 4.0 | 5/5, 4/5 | 75.0 ± 7.1 | 0 | 0.500 | 0.050 | 1 | 5 | 2 | 0.000 | zero thrust |"
    with pytest.raises(FileNotFoundError):
        results_deploy.hil(tmp_path / "nothing")


def test_hil_timing_and_hostile_tables_by_hand(tmp_path):
    import json

    from pipeline import deploy as results_deploy

    head = ("scenario,declared_period_s,tick_period_p99_s,declared_max_pose_age_s,pose_age_p99_s,declared_detection_latency_s,"
            "detection_age_p99_s,declared_slew_per_s,command_slew_p99_per_s,violations_tick_period,violations_pose_age,"
            "violations_detection_latency,violations_actuator_slew")  # fmt: skip
    for k, (tick, det) in enumerate(((0.12, "0.7"), (0.11, "nan"))):
        d = tmp_path / "hil" / f"seed{k}"
        d.mkdir(parents=True)
        (d / "hil.csv").write_text(f"{head}\nin-process: goals,,,,,,,,,,,,\n"
                                   f"late detections,0.1,{tick},1.0,0.06,0.25013,{det},1.0,4.5,{k},0,{3 + k},10\n"
                                   f"goals (nominal),0.1,0.1,1.0,0.05,0.25013,nan,1.0,8,0,0,0,{k}\n")  # fmt: skip
    lines, _ = results_deploy.hil_timing(tmp_path)
    assert lines[2] == "| *declared (the bundle's manifest)* | 0.1 | ≤ 1 | ≤ 0.25 | 1 |  |"
    assert lines[3] == "| late detections | 0.120 | 0.060 | 0.700 | 4.500 | 1, 0, 7, 20 |"  # the NaN (none arrived) is left out
    assert lines[4] == "| goals (nominal) | 0.100 | 0.050 | none arrived | 8.000 | 0, 0, 0, 1 |"
    runs = {"undisturbed": {"captured": 5, "targets": 5, "time_s": 69.3, "capture_times_s": [7.6, 69.3],
                            "hostile_sent_per_side": 0, "dropped": {"twin": {"short": 0}, "runtime": {"wrong_peer": 0}}},
            "hostile": {"captured": 5, "targets": 5, "time_s": 69.3, "capture_times_s": [7.6, 69.3], "hostile_sent_per_side": 12,
                        "dropped": {"twin": {"short": 4, "bad_tag": 8}, "runtime": {"wrong_peer": 11}}}}  # fmt: skip
    (tmp_path / "hil_hostile.json").write_text(json.dumps({"hostile": 1, "speedup": 2.0, "window_s": [1.0, 60.0], "runs": runs}))
    lines, _ = results_deploy.hil_hostile(tmp_path)
    assert lines[2:4] == ["| undisturbed | 5/5 | 69.3 | 0 | 0 | 0 |", "| hostile | 5/5 | 69.3 | 12 | short 4, bad_tag 8 | wrong_peer 11 |"]
    assert "NOT all dropped" in lines[-1] and "identical to the undisturbed run: 7.6, 69.3 s" in lines[-1]  # 11 of 12 at the runtime


def test_readme_search_and_capture_bullet_by_hand(tmp_path):
    from pipeline import readme as results_readme

    d = tmp_path / "search_and_capture"
    d.mkdir()
    cols = "group,arbiter,perception,runs,bottles,captured_autonomous,time_autonomous_s,time_autonomous_s_std,total_distance_m"
    # the paper's Gazebo: E1 1509.2 s; E2 Small 140.4 s / 73.4 m, Large 597.2 s / 322.5 m
    rows = ["E1,paper,SP,25,100,100,1200,100,500", "E1,tracking,SP,25,100,100,600,50,250", "E1,tour,SP,25,100,100,660,50,260",
            "E2-small,paper,SP,5,5,5,126.36,2,73.4", "E2-small,tracking,SP,5,5,5,120,1,60",
            "E2-large,paper,SP,5,5,5,597.2,6,290.25", "E2-large,tracking,SP,5,5,4,500,6,280"]  # fmt: skip
    (d / "summary.csv").write_text("\n".join([cols, *rows]) + "\n")
    line = results_readme.sac(tmp_path)[0][0]
    assert "over **5 policies**" in line and "E1 catches 100 of 100 bottles in 1200 ± 100 s (the paper's Gazebo: 1509 s)" in line
    assert "within 10 % of the paper's Gazebo time and distance" in line  # 126.36 / 140.4 and 290.25 / 322.5: -10 %
    # the tracker catches fewer in E2-large; it saves 50 % (E1), 5 % (E2-small), 16 % (E2-large)
    assert "catches fewer than μ in E2-large (E3 with rendered frames included), in 5–50 % less time" in line
    assert line.endswith("takes the tracker's mean time × 1.10 in E1.")


def test_gym_ppo_line_by_hand(tmp_path):
    (tmp_path / "gym_ppo").mkdir()
    rows = [(1, 1e6, 2, "nan"), (2, 2e6, 4, 0.95), (3, 3e6, 6, 0.8), (4, 4e6, 8, 0.92), (5, 5e6, 10, 0.95)]
    (tmp_path / "gym_ppo" / "train_log.csv").write_text("iteration,env_steps,wall_s,episodes,success_rate\n" + "".join(
        f"{i},{s},{w},10,{sr}\n" for i, s, w, sr in rows))  # fmt: skip
    (line,), _ = results.gym_ppo(tmp_path)
    # held from iteration 4 (iteration 3 dips below 0.9); the last 10 are all 5 with NaN: mean NaN
    assert "5 iterations (5.0 M env steps, 10 s" in line and "≥ 0.9 from iteration 4 on (4.0 M steps, 8 s)" in line


def test_search_and_capture_findings_and_tables_by_hand(tmp_path):
    from pipeline import sac as results_sac

    d = tmp_path / "search_and_capture"
    cols = ("group,arbiter,policy,seed,bottles,captured_autonomous,time_autonomous_s,total_distance_m,near_misses,"
            "replans,replan_ms_mean,replan_ms_max")  # fmt: skip
    files = {"main": ["E1,paper,p0,0,100,100,1000,500,5,,,", "E1,tracking,p0,0,100,100,600,300,4,,,",
                      "E1,tour,p0,0,100,100,660,310,1,10,2.0,30", "E1,paper,p0,1,100,100,1200,520,6,,,",
                      "E1,tracking,p0,1,100,100,500,280,2,,,", "E1,tour,p0,1,100,100,450,270,3,20,4.0,50",
                      "cluster,paper,p0,0,30,30,400,150,2,,,", "cluster,tracking,p0,0,30,30,200,80,1,,,",
                      "cluster,tour,p0,0,30,30,150,70,0,5,1.0,3", "drift,paper,p0,0,6,5,70,30,1,,,",
                      "drift,tracking,p0,0,6,6,60,28,0,,,", "drift,tour,p0,0,6,6,66,29,0,3,0.5,1"],
             # the paper's Gazebo E2: Small 140.4 s / 73.4 m, Large 597.2 s / 322.5 m
             "e2": ["E2-small,paper,p0,0,5,5,126.36,73.4,0,,,", "E2-large,paper,p0,0,5,5,597.2,290.25,0,,,"],
             "e3": ["E3-small,tracking,p0,0,10,10,100,50,0,,,", "E3-small,tour,p0,0,10,10,90,45,0,4,1.0,2",
                    "E3-large,tracking,p0,0,15,15,300,150,0,,,", "E3-large,tour,p0,0,15,15,300,150,0,6,1.0,2"]}  # fmt: skip
    for part, rows in files.items():
        (d / part).mkdir(parents=True)
        (d / part / "runs.csv").write_text("\n".join([cols, *rows]) + "\n")
    lines = results_sac.sac_findings(tmp_path)[0]
    # E1: the tracker 550 s against μ's 1100 s; drift: 6 of 6 against 5
    assert "the tracker needs 50 % less time than μ (550 s against 1100 s; the paper's Gazebo run took 1509 s)" in lines[0]
    assert lines[0].endswith("it catches 6.0 of 6 drifting bottles (μ catches 5.0).")
    assert "Small 126 s / 73 m against the paper's Gazebo 140 s / 73 m (−10 % / +0 %); Large 597 s / 290 m" in lines[1]
    assert lines[1].endswith("(+0 % / −10 %).")
    # the tour per run: E1 660/600 = 1.1 and 450/500 = 0.9, mean 1.00, faster in 1; cluster 0.75; drift 1.10
    tour = lines[2]
    assert "1.00 × the greedy tracker's in E1 (faster in 1 of 2 runs) and 0.75 × in the dense clusters (faster in 1 of 1" in tour
    assert "Both arbiters catch every bottle in both scenarios." in tour
    assert "as many as the greedy tracker in 1 of 1 runs (more in 0), at 1.10 × its time" in tour
    assert "E3: 0.90 × (Small) and 1.00 × (Large)" in tour and "cluster 0.0 against 1.0; E1 2.0 against 3.0." in tour
    assert "3.00 ms on average in E1" in lines[-1] and "took 50 ms) and 1.00 ms in the clusters." in lines[-1]
    # the recipe's two tables, in order, and the perception table with its NaN cells as dashes
    (d / "table.md").write_text("| a |\n|---|\n| 1 |\n\n| b |\n|---|\n| 2 |\n")
    assert results_sac.SAC_SECTIONS["sac-speed"](tmp_path)[0] == ["| b |", "|---|", "| 2 |"]
    (d / "e3" / "perception.csv").write_text("range_m,frames,detection_rate,detections,error_median_m,error_p90_m\n"
                                             "0-2,10,0.95,12,0.031,0.049\nfalse detections,0,nan,3,nan,nan\n")  # fmt: skip
    p = results_sac.sac_perception(tmp_path)[0]
    assert "all 4 rendered runs" in p[0] and p[-2:] == ["| 0-2 | 10 | 0.95 | 12 | 0.03 | 0.05 |", "| false detections | 0 | – | 3 | – | – |"]


def test_flow_tables_and_findings_by_hand(tmp_path):
    from pipeline import flow as results_flow

    d = tmp_path / "flow"
    (d / "training").mkdir(parents=True)
    cols = "group,seed,stage,condition,current_speed,current_toward_deg,wind_speed,wind_toward_deg,NT,NE_20Hz,ER,FD,PD,SR"
    rows = []
    for g, seed, sr_ideal in (("paper", 0, 1.0), ("paper", 1, 1.0), ("robust", 0, 1.0), ("robust", 1, 0.2)):
        for stage in ("1", "2"):
            nt = {"paper": 2.0, "robust": 2.2}[g]  # robust +10 % NT in still water
            rows.append(f"{g},{seed},{stage},01-Ideal,0,0,0,0,{nt},30,0.2,0.01,0.0,{sr_ideal if stage == '1' else 0.9}")
            rows.append(f"{g},{seed},{stage},15-Cur20Cross,0.2,90,0,0,2,30,0.2,0.1,0.0,{0.6 if g == 'paper' else 1.0}")
            for toward, sr in ((0, 0.8), (180, 1.0)):  # a 0.3 m/s grid, two directions
                rows.append(f"{g},{seed},{stage},cur0.30@{toward:03d},0.3,{toward},0,0,2,30,0.2,0.1,0.0,"
                            f"{sr if g == 'robust' else 0.5 + 0.1 * seed}")  # fmt: skip
    (d / "rows.csv").write_text("\n".join([cols, *rows]) + "\n")
    (d / "training" / "summary.csv").write_text(
        "seed,wall_s,env_steps_per_s,final_success,goals_reached,all_goals_first_iteration\n"
        "0,300.4,80000,0.8,15,60\n1,250,90000,0.1,4,\nmean,275,85000,0.45,9.5,60\n")  # fmt: skip
    train = results_flow.flow_training(tmp_path)[0]
    assert train[2:] == ["| 0 | 300 | 80,000 | 0.80 | 15 / 15 | 60 |", "| 1 | 250 | 90,000 | 0.10 | 4 / 15 | – |"]
    named = results_flow.flow_named(tmp_path)[0]  # every seed counts, the one that did not learn too
    assert named[0].endswith("paper: 2 of 2; robust: 1 of 2 (seed 1 did not). The tables average over every seed and name the worst one.")
    assert ("| 15-Cur20Cross | 0.2 m/s toward 90° | – | 0.60 ± 0.00 (seed 0: 0.60) | 1.00 ± 0.00 (seed 0: 1.00) | "
            "0.60 ± 0.00 (seed 0: 0.60) | 1.00 ± 0.00 (seed 0: 1.00) |") in named  # fmt: skip
    ideal = next(ln for ln in named if ln.startswith("| 01-Ideal |"))
    assert ideal.startswith("| 01-Ideal | – | – | 1.00 ± 0.00 (seed 0: 1.00) | 0.60 ± 0.57 (seed 1: 0.20) |")  # the failing seed, named
    grid = results_flow.flow_grid(tmp_path)[0]
    # paper: seeds 0 and 1 at 0.5 and 0.6 in both directions -> 0.55 (0.55 at 0°), worst seed 0 at 0.50;
    # robust: both seeds 0.8 / 1.0 -> 0.90 (0.80 at 0°), each seed 0.90
    assert grid[-1] == ("| 0.30 m/s | 0.55 (0.55 at 0°; seed 0: 0.50) | 0.90 (0.80 at 0°; seed 0: 0.90) | "
                        "0.55 (0.55 at 0°; seed 0: 0.50) | 0.90 (0.80 at 0°; seed 0: 0.90) |")  # fmt: skip
    found = results_flow.flow_findings(tmp_path)[0]
    assert found[0].endswith("**not met** by the seed means in 1 of 2 cells (lowest 0.80 at 0.30 m/s toward 0°); per seed, "
                             "0 of 2 seeds meet it; seed 0: 1 of 2 cells below (lowest 0.80 at 0.30 m/s toward 0°); seed 1: "
                             "1 of 2 cells below (lowest 0.80 at 0.30 m/s toward 0°).")  # 180° passes  # fmt: skip
    # robust's still-water SR over both seeds: (1.0 + 0.2) / 2 = 0.6 against the paper's 1.0; PD: 0 in the paper policy, no ratio
    assert found[2].endswith("NT +10 %, NE +0 %, ER +0 %, FD +0 %, SR −40 %.")
    (bullet,) = results_flow.readme_flow(tmp_path)[0]
    assert "(`train-current`, 1 of 2 seeds learned the task)" in bullet and "of 0.3 m/s from 2 directions" in bullet
    assert "stage 1: 0.90 (worst direction 0.80; worst seed, seed 0, 0.90) against the paper policy's 0.55; stage 2: 0.90" in bullet


def test_sysid_and_projection_blocks_by_hand(tmp_path):
    from pipeline import models as results_models

    head = "parameter,nominal,true,fit_mean,fit_spread_std,gauss_newton_std_mean,error_pct\n"
    calm = {"d_lin_u": (0, 2, 1.9, 0.1, 0.01, -5.0), "d_lin_r": (5, 7, 6.86, 0.02, 0.01, -2.0), "d_quad_u": (17, 21, 20.79, 0.1, 0.05, -1.0),
            "d_quad_r": (17, 14, 13.86, 0.06, 0.02, -1.0), "gain_left": (1, 0.92, 0.9108, 0.001, 0.0005, -1.0),
            "gain_right": (1, 1.04, 1.0504, 0.001, 0.0005, 1.0), "cog_y": (0, 0.03, 0.0318, 0.0002, 0.0001, 6.0),
            "d_lin_v": (99.99, 99.99, 100, 2, 0.5, 0.0), "d_quad_v": (99.99, 99.99, 120, 30, 3, 20.0)}  # fmt: skip
    for folder, scale in (("sysid", 1.0), ("sysid_weather", 3.0)):  # the weather fit: 3 x the calm errors
        (tmp_path / folder).mkdir()
        body = "".join(f"{k},{a},{t},{t + (f - t) * scale},{s},{g},{e * scale}\n" for k, (a, t, f, s, g, e) in calm.items())
        (tmp_path / folder / "sysid_parameters.csv").write_text(head + body)
        (tmp_path / folder / "sysid_prediction_error.csv").write_text(
            "parameters,position_rms_mean,final_position_mean_mean,heading_rms_mean\n"
            f"nominal,0.8,1.5,0.2\nidentified,{0.04 * scale},0.06,0.007\ntrue,0.06,0.09,0.017\n")  # fmt: skip
    table = results_models.sysid_parameters(tmp_path)[0]
    assert "| CG y | 0 m | 0.03 m | 0.0318 ± 0.0002 m | 0.0001 | +1.8 mm | +5.4 mm |" in table
    assert "| D_l,u | 0 | 2 | 1.9 ± 0.1 | 0.01 | −5.0 % | −15.0 % |" in table
    pred = results_models.sysid_prediction(tmp_path)[0]
    assert pred[3] == "| identified | **0.040** (20 × smaller) | 0.060 | 0.007 | **0.120** (6.7 ×) |"
    found = results_models.sysid_findings(tmp_path)[0]
    # the forces: worst 2.0 % calm, 6.0 % with weather; the CG 1.8 / 5.4 mm; D_l,u 0.1 / 0.3
    assert "recovered within 6.0 %**, the CG's lateral offset within 5.4 mm and D_l,u (a small term) within 0.30 N s/m" in found[0]
    assert found[1].startswith("- 4 of those 5 come out below the truth") and "(0.040 m against 0.060 m)" in found[1]
    assert "D_q,v scatters by ±25 %" in found[2]  # 30 / 120
    assert "std is 2–10 × smaller" in found[3]  # spread / GN: D_l,u 10, D_l,r 2, D_q,u 2, D_q,r 3, gains 2, CG 2
    (tmp_path / "projection").mkdir()
    cols = "range_m,pixel_10px,pitch_+2deg,pitch_+2deg_compensated\n"
    (tmp_path / "projection" / "projection_error.csv").write_text(
        cols + "2.0,0.1,0.3,0.01\n6.0,0.88,4.2,0.11\n9.0,2.12,9,0.2\n14.0,5.86,20,0.5\n")  # fmt: skip
    (tmp_path / "projection" / "projection_error_twin.csv").write_text(
        "t,fixed_3m,fixed_6m,fixed_9m,compensated_3m,compensated_6m,compensated_9m\n"
        "0,1,2,nan,0.01,0.02,0.03\n0.1,3,4,40,0.03,0.04,0.05\n")  # fmt: skip
    p = results_models.projection(tmp_path)[0]
    assert p[2] == "| ground error for 10 px at 2 / 6 / 9 / 14 m (range from the camera) | 0.10 / 0.88 / 2.12 / 5.86 m (reference 0.10 / 0.88 / 2.1 / 5.9) |"
    assert p[3].endswith("| 4.20 m vs 0.11 m |") and p[4].endswith("| fixed 2 / 3 / 40 m, compensated 0.02 / 0.03 / 0.04 m |")
    assert "`fixed_9m` had no ground point in 1 of 2 frames" in p[-1]


def test_metric_corrections_and_pd_path_by_hand(tmp_path):
    from pipeline import models as results_models

    (tmp_path / "metric_corrections").mkdir()
    (tmp_path / "metric_corrections" / "table.md").write_text(
        "| stage | condition | NE old / new (old bias) | FD old / new, largest change [m] | NT old / new | SR changed |\n"
        "|---|---|---|---|---|---|\n| 1 | 01-Ideal | 16.56 / 16.15 (+2.5 %) | 0.0111 / 0.0005, 0.0276 | 2.036 / 2.029 | 0 of 15 |\n"
        "| 1 | 12-PNoise50px | 16.61 / 16.25 (+2.2 %) | 0.0163 / 0.0081, 0.0198 | 2.027 / 2.017 | 0 of 15 |\n"
        "| 2 | 01-Ideal | 17.71 / 17.71 (+0.0 %) | 0.0371 / 0.0334, 0.0312 | 2.057 / 2.048 | 0 of 15 |\n")  # fmt: skip
    lines = results_models.metric_corrections(tmp_path)[0]
    assert len(lines) == 7 and lines[-1] == ("The old stage-1 NE was biased by +2.2 to +2.5 % (stage 2 recorded no command after "
                                             "the crossing); the largest FD change over these trials is 3.1 cm.")  # fmt: skip
    # the paper's simulated PD: 01-Ideal 0.11, 03-NoRateLim 0.22 (asvrl/evaluation/data/paper_table_metrics.csv)
    (tmp_path / "sweep_summary.csv").write_text(
        "variant,condition,stage,metric,n_seeds,mean,std,ci95\nrate_limited,01-Ideal,1,PD_path,5,0.12,0,0\n"
        "rate_limited,01-Ideal,2,PD_path,5,0.5,0,0\nno_rate_limit,03-NoRateLim,1,PD_path,5,0.07,0,0\n"
        "no_rate_limit,01-Ideal,1,PD_path,5,0.01,0,0\nlos_baseline,03-NoRateLim,1,PD_path,5,0.01,0,0\n")  # fmt: skip
    (line,) = results_models.pd_path(tmp_path)[0]
    assert line.startswith("With the sweep's five-seed policies PD_path is 0.070–0.120 m in stage 1 against the paper's PD of 0.11–0.22 m")
    assert "below the paper in 1 of 2 conditions" in line


def test_time_to_policy_findings_by_hand(tmp_path):
    (tmp_path / "time_to_policy").mkdir()
    head = "trainer,config,seed,solve_iteration,solve_train_s,s1_NT,s1_NE_20Hz,s1_ER,s1_SR\n"
    rows = ["asvrl,paper,0,35,80,5,60,0.7,1", "asvrl,paper,1,45,100,5,60,0.7,1", "rsl_rl,paper,0,25,60,5,60,0.5,1",
            "rsl_rl,paper,1,25,64,5,60,0.5,1", "asvrl,paper-per-network,0,20,50,5,60,0.5,1",
            "asvrl,paper-per-network,1,30,54,5,60,0.5,1",
            "asvrl,fast,0,100,25,2.0,33,0.20,1", "asvrl,fast,1,110,35,2.1,34,0.60,1", "asvrl,fast,2,,,2.0,33,0.22,1"]  # fmt: skip
    (tmp_path / "time_to_policy" / "runs.csv").write_text(head + "\n".join(rows) + "\n")
    (tmp_path / "sweep_summary.csv").write_text(
        "variant,condition,stage,metric,n_seeds,mean,std,ci95\n" + "".join(
            f"rate_limited,01-Ideal,1,{m},5,{v},0,0\n" for m, v in (("NT", 2.0), ("NE_20Hz", 33.0), ("ER", 0.2), ("SR", 1.0))))  # fmt: skip
    lines = results.time_to_policy_findings(tmp_path)[0]
    assert "a median of 25 iterations against rsl_rl's 25, in 52.0 s of training against 62.0 s" in lines[0]
    assert lines[0].endswith("with the joint clip it takes 40 iterations and 90.0 s.")
    assert lines[1].endswith("in a median of 30.0 s: the ≤ 60 s target is met, the ≤ 30 s moonshot met.")
    # fast: NT 2.033 (+1.7 %), NE 33.33 (+1 %), ER 0.34 (+70 %: seed 1 at 0.60), SR 1
    assert "NT 2.03 against 2.00 s: within 10 %" in lines[2]
    assert "ER 0.34 against 0.20 rad: **not** within 10 % (seed 1 at 0.60, the others 0.20–0.22)" in lines[2]


def test_norate_and_gap_direction_readings_by_hand(tmp_path):
    from pipeline import norate as results_norate

    for d in ("norate_trainer", "norate_screen", "gap_direction/rate_limited", "gap_direction/no_rate_limit"):
        (tmp_path / d).mkdir(parents=True)
    cols = "03_s1_ER,03_s1_NE20,03_s1_SR,03_s2_SR,03_s1_mean_abs_command,03_s1_limiter_binds"
    (tmp_path / "norate_trainer" / "rows.csv").write_text(
        f"trainer,seed,{cols}\nrsl_rl,0,0.40,35,1,1,0.45,0.17\nrsl_rl,1,0.30,36,1,1,0.47,0.17\n"
        "asvrl,0,0.20,36,1,1,0.43,0.08\nasvrl,1,0.10,34,1,1,0.45,0.11\n")  # fmt: skip
    (tmp_path / "sweep_summary.csv").write_text("variant,condition,stage,metric,n_seeds,mean,std,ci95\n"
                                                "no_rate_limit,03-NoRateLim,1,ER,5,0.27,0.15,0\n")  # fmt: skip
    (line,) = results_norate.norate_trainer_reading(tmp_path)[0]
    assert "ER 0.40 and 0.30 against asvrl's 0.20 and 0.10 on seeds 0, 1; the limiter binds on 17 % of thruster-steps against 8–11 %" in line
    assert "a mean |command| of 0.43–0.47. The trainer moves the mean ER by 0.20 rad, beyond the sweep's" in line  # 0.35 - 0.15 > 0.15
    rows = ["baseline,0,0.50,40.0,1,1,0.45,0.28", "baseline,1,0.10,35.0,1,1,0.44,0.09", "rescale,0,0.20,35.5,1,1,0.44,0.12",
            "rescale,1,0.30,36.5,1,1,0.44,0.14", "200-its,0,0.60,41.0,1,1,0.5,0.4", "200-its,1,0.20,34.0,1,1,0.5,0.1",
            "old-thrust,0,2.0,120,0.1,0.0,0.5,0.02", "old-thrust,1,4.0,140,0.0,0.0,0.5,0.02"]  # fmt: skip
    (tmp_path / "norate_screen" / "rows.csv").write_text(f"candidate,seed,{cols}\n" + "\n".join(rows) + "\n")
    s = results_norate.norate_screen_reading(tmp_path)[0]
    assert s[0].startswith("- `rescale` **change nothing beyond the seed spread**: 03 stage-1 ER 0.25 (candidate means; "
                           "the baseline's seeds: 0.50, 0.10), NE₂₀ 36.0, SR 1.00, the limiter binding on 13 %")  # fmt: skip
    assert s[1].endswith("ER 0.50 → 0.60 and 0.10 → 0.20, NE₂₀ 40.0 → 41.0 and 35.0 → 34.0.")
    assert "SR 0.05 in stage 1 and 0.00 in stage 2, ER 2.00–4.00 (mean 3.00), NE₂₀ 120–140 (the paper's 58.5)" in s[2]
    assert "negative ER" not in s[2]
    # a quiet candidate below both baseline seeds, an old-thrust seed that never faced its goals; rows in any seed order
    rows += ["cog-walk,1,0.06,36,1,1,0.43,0.07", "cog-walk,0,0.04,36,1,1,0.43,0.07", "old-thrust,2,-0.02,47,0.07,0.0,0.2,0.01"]
    (tmp_path / "norate_screen" / "rows.csv").write_text(f"candidate,seed,{cols}\n" + "\n".join(rows[::-1]) + "\n")
    s = results_norate.norate_screen_reading(tmp_path)[0]
    assert s[0].startswith("- `rescale`, `cog-walk` stay within the baseline's seeds in 1 of 2 cases (`cog-walk` 0.05 turn less "
                           "than either baseline seed; none turns more): 03 stage-1 ER 0.05–0.25 (candidate means; the "
                           "baseline's seeds: 0.50, 0.10)")  # fmt: skip
    assert s[1].endswith("ER 0.50 → 0.60 and 0.10 → 0.20, NE₂₀ 40.0 → 41.0 and 35.0 → 34.0.")  # seed 0 first
    assert "A negative ER: on average the boat rotated less than its initial bearing" in s[2]
    # gap direction: two conditions, stage 2 above stage 1 in both; all off lands 0.01 above / 0.03 below
    g = "group,policy,variant,condition,ER\n"
    var = [("stage 1", 0.20, 0.30), ("stage 2 (default twin)", 0.30, 0.40), (results_norate.MCU_ONLY, 0.25, 0.35),
           (results_norate.ALL_OFF, 0.21, 0.27)]  # fmt: skip
    (tmp_path / "gap_direction" / "rate_limited" / "rows.csv").write_text(
        g + "".join(f"r,p0,\"{v}\",01-Ideal,{a}\nr,p0,\"{v}\",09-DynPertStr,{b}\n" for v, a, b in var))  # fmt: skip
    (tmp_path / "gap_direction" / "no_rate_limit" / "rows.csv").write_text(g)
    gd = results_norate.gap_direction_reading(tmp_path)[0]
    # the paper: 01 0.21 / 0.18, 09 0.34 / 0.25: the field below in both, by 0.03-0.09
    assert gd[0] == "- The paper's field ER is below its simulation ER in 2 of 2 conditions (by 0.03–0.09 rad); ours, stage 2 against stage 1, is above in 2 of 2."
    assert "stays above stage 1 in 2 of 2 conditions" in gd[1]
    assert gd[2].endswith("within 0.03 rad of stage 1 outside 03/04, and more than 0.02 rad below it in 1 of 2 conditions (09-DynPertStr).")
    # 0.10 above stage 1 in both; the MCU's ticking 0.05 and 0.00, the sensor errors (no "both out" variant) not given
    assert gd[3] == "- Stage 2's mean ER above stage 1 over the 2 conditions: 0.10 rad. Taken out one at a time, largest first: the MCU's 20 Hz ticking 0.05."
    assert gd[4] == "- Per rate-limited policy (stage 2 minus stage 1, mean over its 2 conditions): p0 0.10 rad."
    # the MCU at 10 Hz puts 09 below stage 1: the reading must not say the ticking does not matter
    var[2] = (results_norate.MCU_ONLY, 0.25, 0.29)
    (tmp_path / "gap_direction" / "rate_limited" / "rows.csv").write_text(
        g + "".join(f"r,p0,\"{v}\",01-Ideal,{a}\nr,p0,\"{v}\",09-DynPertStr,{b}\n" for v, a, b in var))  # fmt: skip
    gd = results_norate.gap_direction_reading(tmp_path)[0]
    assert gd[1].endswith("stays above stage 1 in 1 of 2 conditions, against 2 with the default twin: the MCU's ticking "
                          "moves the direction in 1 of them.")  # fmt: skip


def test_flow_ablation_table_by_hand(tmp_path):
    from pipeline import flow as results_flow

    (tmp_path / "flow_ablation").mkdir()
    cols = "group,seed,stage,condition,current_speed,current_toward_deg,wind_speed,wind_toward_deg,NT,NE_20Hz,ER,FD,PD,SR"
    rows = ["bow,0,1,01-Ideal,0,0,0,0,2,30,0.2,0.01,0,1.0", "course,0,1,01-Ideal,0,0,0,0,2,30,0.2,0.01,0,0.93"]
    for g, srs in (("bow", (1.0, 0.9, 0.6, 0.1)), ("course", (1.0, 1.0, 1.0, 0.8))):
        for (sp, d), sr in zip(((0.1, 0), (0.1, 90), (0.3, 0), (0.3, 90)), srs):
            rows.append(f"{g},0,1,cur{sp:.2f}@{d:03d},{sp},{d},0,0,2,30,0.2,0.1,0,{sr}")
    (tmp_path / "flow_ablation" / "rows.csv").write_text("\n".join([cols, *rows]) + "\n")
    t = results_flow.flow_ablation(tmp_path)[0]
    assert t[0] == "| training (one seed each) | mean SR over directions at 0.1 / 0.3 m/s (worst direction at 0.3) | 01-Ideal SR |"
    assert t[2].endswith("`train-current-bow` | 0.95 / 0.35 (0.10) | 1.00 |")
    assert t[3].endswith("(the flow section's seed 0) | 1.00 / 0.90 (0.80) | 0.93 |")


def test_the_library_never_imports_the_pipeline():
    """The pipeline sits beside asvrl: it renders the library's results, the library knows nothing of it."""
    lib = ROOT / "asvrl"
    hits = [str(p.relative_to(ROOT)) for p in lib.rglob("*.py") if re.search(r"^\s*(from|import) pipeline\b", p.read_text(), re.M)]
    assert hits == []
