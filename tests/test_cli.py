"""The command line: a real run end to end, and every user mistake exits 2 with one line."""

import json
import subprocess
import sys

import pytest

from ddpg_core.cli import main


def test_train_writes_json_and_checkpoint_then_eval(tmp_path, capsys):
    out, ckpt = tmp_path / "run.json", tmp_path / "agent.pt"
    argv = ["train", "--algo", "ddpg", "--steps", "400", "--seed", "1", "--eval-every", "200",
            "--eval-episodes", "2", "--set", "learning_starts=100", "--set", "tau=0.01",
            "--out", str(out), "--save", str(ckpt)]  # fmt: skip
    assert main(argv) == 0
    line = capsys.readouterr().out.strip()
    assert line.startswith("ddpg on Pendulum-v1 (seed 1): 400 steps in")
    run = json.loads(out.read_text())
    assert run["config"]["tau"] == 0.01 and run["config"]["hidden_sizes"] == [64, 64]
    assert [e["step"] for e in run["episodes"]] == [200, 400]
    assert set(run["episodes"][0]) == {"step", "return"}
    assert [e["step"] for e in run["evals"]] == [200, 400]
    assert all(e["wall_s"] > 0 for e in run["evals"])
    assert run["evals"][0]["wall_s"] < run["evals"][1]["wall_s"] <= run["wall_s"]
    assert run["status"] == "finished" and run["solved_step"] is None
    assert main(["eval", "--load", str(ckpt), "--episodes", "2"]) == 0
    assert "2 episodes, return" in capsys.readouterr().out


def test_every_algorithm_trains_from_the_command_line(capsys):
    for algo in ("qlearning", "dqn", "dpg"):
        assert main(["train", "--algo", algo, "--steps", "200", "--eval-every", "200",
                     "--eval-episodes", "1"]) == 0  # fmt: skip
    assert capsys.readouterr().out.count("200 steps in") == 3


def test_diverged_run_is_reported(tmp_path, capsys):
    out = tmp_path / "run.json"
    sets = ["actor_lr=1", "critic_lr=1", "tau=1", "gamma=1", "learning_starts=100"]
    argv = ["train", "--steps", "2000", "--eval-episodes", "1", "--out", str(out)]
    assert main(argv + [a for s in sets for a in ("--set", s)]) == 0
    run = json.loads(out.read_text())
    assert run["status"] == "diverged" and "Training diverged" in run["reason"]
    assert "DIVERGED" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["train", "--algo", "ppo"], "invalid choice: 'ppo'"),
        (["train", "--steps", "0"], "must be at least 1"),
        (["train", "--steps", "many"], "invalid positive_int value"),
        (["train", "--set", "tau=1.5"], r"tau must be in \(0, 1\]; got 1.5"),
        (["train", "--set", "tau"], "--set expects key=value"),
        (["train", "--set", "taus=0.1"], "unknown setting 'taus'; known settings: actor_lr, "),
        (["train", "--set", "LIVE=tau"], "unknown setting 'LIVE'"),  # a ClassVar, not a field
        (["train", "--algo", "td3", "--set", "policy_delay=0"], r"policy_delay must be in \[1"),
        (["train", "--set", "batch_size=big"], "batch_size expects a whole number"),
        (["train", "--set", "hidden_sizes=a,b"], "hidden_sizes expects whole numbers"),
        (["train", "--set", "noise=pink"], "noise must be one of ou, gaussian"),
        (["train", "--preset", "slow"], "ddpg has no preset 'slow'"),
        (["train", "--algo", "dqn", "--preset", "paper"], "dqn has no preset"),
        (["train", "--env", "NoSuchEnv-v0"], "NoSuchEnv"),
        (["train", "--algo", "ddpg", "--env", "CartPole-v1"], "needs continuous"),
        (["eval", "--load", "/nonexistent/agent.pt"], "cannot read"),
        (["eval"], "required: --load"),
        (["fly"], "invalid choice"),
        ([], "required: command"),
    ],
)
def test_bad_input_exits_2_with_one_line(argv, message, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("ddpg_core: error: ")
    assert pytest.importorskip("re").search(message, err), err


def test_bad_checkpoint_file_and_unwritable_out(tmp_path, capsys):
    junk = tmp_path / "junk.pt"
    junk.write_bytes(b"not a checkpoint")
    assert main(["eval", "--load", str(junk)]) == 2
    assert "not a readable checkpoint" in capsys.readouterr().err
    argv = ["train", "--steps", "10", "--out", str(tmp_path / "no" / "dir" / "run.json")]
    assert main(argv) == 2
    assert "No such file or directory" in capsys.readouterr().err


def test_module_entry_point_has_no_traceback():
    proc = subprocess.run([sys.executable, "-m", "ddpg_core", "train", "--set", "gamma=2"],
                          capture_output=True, text=True, timeout=120)  # fmt: skip
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert proc.stderr.strip() == "ddpg_core: error: gamma must be in [0, 1]; got 2.0"
