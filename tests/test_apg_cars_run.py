"""The car APG run folder (`agents.apg.car_run`), `train --preset apg-half|apg-full`, and the
run-folder code every trainer shares (`agents.run_folder`).

The presets are the shipped policies' recipes (their JSON's config, field by field); a run
cut after 2 iterations and resumed ends at the uninterrupted run's weights and Adam state
(1e-12: bit for bit in practice), with and without randomisation and preview; a damaged
checkpoint falls back to the previous one; each trainer writes its own checkpoint format
and an APG run folder of the old format still resumes; the CLI trains, exports the pair
with its provenance, says what an interrupt kept, and refuses bad input in one line before
any work.
"""

import argparse
import dataclasses
import json
import shlex

import pytest
import torch

from suspensionlab.agents import run_folder
from suspensionlab.agents.apg.car_config import PRESETS, CarAPGConfig, preset
from suspensionlab.agents.apg.car_run import CarRun, training_command
from suspensionlab.agents.ddpg import checkpoint as ckpt
from suspensionlab.cli import main
from suspensionlab.common.validation import InputError
from suspensionlab.controllers.policy import PRETRAINED_DIR, load_policy_file

TINY = dict(roads=2, steps=40, hidden=(8,), iterations=4, init_iterations=1, init_epochs=20,
            checkpoint_every=2, hump_fraction=0.5)
TINY_SET = [f"{k}={v!r}" for k, v in TINY.items()]


@pytest.mark.parametrize("vehicle", ["half", "full"])
def test_the_presets_are_the_shipped_recipes(vehicle):
    shipped = json.loads((PRETRAINED_DIR / f"pretrained-{vehicle}.json").read_text())
    mine = json.loads(PRESETS[f"apg-{vehicle}"].to_json())
    assert {k: mine[k] for k in shipped["config"]} == shipped["config"]
    assert not PRESETS[f"apg-{vehicle}"].randomised
    assert set(mine) - set(shipped["config"]) == {
        "groups", "actuator_lag", "actuator_delay", "sensor_noise", "spread", "preview",
        "checkpoint_every", "preset"}


def _same(a: CarRun, b: CarRun) -> None:
    for p, q in zip(a.trainer.actor.state_dict().values(),
                    b.trainer.actor.state_dict().values(), strict=True):
        torch.testing.assert_close(p, q, rtol=0, atol=1e-12)
    sa, sb = a.trainer.optimizer.state_dict()["state"], b.trainer.optimizer.state_dict()["state"]
    for k in sa:
        torch.testing.assert_close(sa[k]["exp_avg_sq"], sb[k]["exp_avg_sq"], rtol=0, atol=1e-12)
    strip = lambda rows: [{k: v for k, v in r.items() if k != "cpu_s"} for r in rows]  # noqa
    assert strip(a.trainer.rows) == strip(b.trainer.rows)


@pytest.mark.parametrize("name, kw", [
    ("apg-half", {}),
    ("apg-full", dict(observation="state-preview:3", groups=2, actuator_lag=(0.0, 0.01),
                      actuator_delay=(0, 1), sensor_noise=0.02, spread="payload"))])
def test_a_cut_and_resumed_run_is_the_straight_run(tmp_path, name, kw):
    config = preset(name, **TINY, **kw)
    straight = CarRun.new(config, tmp_path / "straight", progress=False)
    straight.train()
    cut = CarRun.new(config, tmp_path / "cut", progress=False)
    cut.train(until=2)
    assert cut.checkpointed == 2 and cut.iteration == 2
    resumed = CarRun.resume(tmp_path / "cut", progress=False)
    assert resumed.iteration == 2 and resumed.resume_notice is None
    resumed.train()
    _same(straight, resumed)
    state = ckpt.load_checkpoint(tmp_path / "cut" / "checkpoint.pt")
    assert state["format"] == "suspensionlab-apg-car-checkpoint" and state["iteration"] == 4
    a = load_policy_file(tmp_path / "cut" / "policy.safetensors")
    b = load_policy_file(tmp_path / "straight" / "policy.safetensors")
    assert all((x == y).all() for x, y in zip(a.weights, b.weights, strict=True))
    assert resumed.trainer.cpu_s > cut.trainer.cpu_s        # counted over the resume


def test_a_damaged_checkpoint_falls_back_to_the_previous_one(tmp_path):
    run = CarRun.new(preset("apg-half", **TINY), tmp_path / "r", progress=False)
    run.train()
    path = tmp_path / "r" / "checkpoint.pt"
    path.write_bytes(path.read_bytes()[:5000])                  # truncated by a full disk
    back = CarRun.resume(tmp_path / "r", progress=False)
    assert back.iteration == 2 and "checkpoint.pt" in back.resume_notice
    assert "(iteration 2)" in back.resume_notice


def test_a_checkpoint_of_another_config_is_refused(tmp_path):
    run = CarRun.new(preset("apg-half", **TINY), tmp_path / "r", progress=False)
    run.train(until=2)
    cfg = tmp_path / "r" / "apg_car.json"
    cfg.write_text(cfg.read_text().replace('"lr": 0.002', '"lr": 0.003'))
    with pytest.raises(InputError, match="checkpoint config"):
        CarRun.resume(tmp_path / "r", progress=False)


def test_each_trainer_writes_its_format_and_an_old_apg_folder_resumes(tmp_path):
    from suspensionlab.agents.apg.config import preset as apg_preset
    from suspensionlab.agents.apg.trainer import APGTrainer

    tiny = dict(steps=40, roads=2, iterations=2, validation_roads=2, validate_every=2,
                checkpoint_every=2, observation="state", hidden=(8,))
    APGTrainer(apg_preset("apg-preview", **tiny), tmp_path / "apg", progress=False).train()
    path = tmp_path / "apg" / "checkpoint.pt"
    state = ckpt.load_checkpoint(path)
    assert state["format"] == "suspensionlab-apg-checkpoint" == run_folder.APG.format
    assert run_folder.kind_of(tmp_path / "apg") is run_folder.APG
    for key in ("format", "version", "sha256"):
        state.pop(key)
    ckpt.save_checkpoint(path, state, keep_previous=False)       # as an earlier version did
    assert ckpt.load_checkpoint(path)["format"] == ckpt.FORMAT
    assert APGTrainer.resume(tmp_path / "apg", progress=False).iteration == 2
    # A car run's reader takes only the car's format.
    with pytest.raises(InputError, match="suspensionlab-apg-car-checkpoint"):
        ckpt.load_checkpoint(path, run_folder.CAR_APG.formats)
    with pytest.raises(ValueError):
        ckpt.save_checkpoint(tmp_path / "x.pt", {}, format_name="pickle")


def test_a_resumed_run_from_a_larger_machine_is_capped_with_one_warning(tmp_path):
    from suspensionlab.common.limits import machine_cores

    before = torch.get_num_threads()
    try:
        cores = machine_cores()
        big = preset("apg-half", **TINY, torch_threads=cores + 1)
        with pytest.raises(InputError, match="torch_threads"):
            CarRun.new(big, tmp_path / "new", progress=False)
        (tmp_path / "r").mkdir()
        run_folder.write_config(tmp_path / "r", run_folder.CAR_APG, big.to_json())
        back = CarRun.resume(tmp_path / "r", progress=False)
        assert back.iteration == 0 and torch.get_num_threads() == cores
        assert f"torch_threads = {cores + 1}" in back.resume_warning
        assert "apg_car.json" in back.resume_warning and "\n" not in back.resume_warning
    finally:
        torch.set_num_threads(before)


def test_the_training_command_makes_the_same_config():
    """Parsed back by the CLI's --set reader, `training_command` gives the config again."""
    from suspensionlab.commands.train import parse_set

    c = preset("apg-full", **TINY, weights={"deflection": 0.3}, observation="state-preview:4",
               preview={"noise": 0.001}, spread="tyre", actuator_delay=(1, 2), seed=3)
    words = shlex.split(training_command(c))
    assert words[:6] == ["suspensionlab", "train", "--preset", "apg-full", "--seed", "3"]
    sets = [words[i + 1] for i, w in enumerate(words) if w == "--set"]
    assert preset("apg-full", seed=3, **parse_set(sets, CarAPGConfig)) == c


def test_cli_trains_resumes_exports_and_refuses_bad_input(tmp_path, capsys, monkeypatch):
    from suspensionlab.commands import train

    monkeypatch.chdir(tmp_path)
    sets = [w for s in TINY_SET for w in ("--set", s)]
    assert main(["train", "--preset", "apg-half", *sets, "--out", "run", "--until", "2",
                 "--no-progress"]) == 0
    assert main(["train", "--resume", "run", "--export", "exp", "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert "resuming run at iteration 2 of 4" in out and "exp/pretrained-half.json" in out
    info = json.loads((tmp_path / "exp" / "pretrained-half.json").read_text())
    assert info["vehicle"] == "half" and info["iterations"] == 4 and info["seed"] == 0
    assert info["config"]["weights"]["deflection"] == 0.4 and info["train_cpu_s"] > 0
    assert info["command"].startswith("suspensionlab train --resume run")
    assert info["train_command"].startswith("suspensionlab train --preset apg-half --seed 0")
    assert "4 iterations x 2 training roads x 40 steps" in info["budget"]
    shipped = load_policy_file(tmp_path / "exp" / "pretrained-half.safetensors")
    kept = load_policy_file(tmp_path / "run" / "policy.safetensors")
    assert shipped.observation == "state" and shipped.vehicle == "half"
    assert all((a == b).all() for a, b in zip(shipped.weights, kept.weights, strict=True))
    run = CarRun.resume(tmp_path / "run", progress=False)
    assert train._kept(argparse.Namespace(export=None), tmp_path / "run", run) == (
        f"kept {tmp_path / 'run'} up to its checkpoint of iteration 4 of 4; resume with: "
        f"suspensionlab train --resume {tmp_path / 'run'}")
    for argv, needle in (
            (["--preset", "apg-full", "--minutes", "2", "--out", "m"], "--minutes"),
            (["--preset", "apg-full", "--set", "groups=20", "--out", "g"], "groups = 20"),
            (["--preset", "apg-full", "--set", "actuator_lag=[0.1,0]", "--out", "g"],
             "actuator_lag"),
            (["--preset", "apg-full", "--out", "run"], "holds a run already")):
        assert main(["train", *argv, "--no-progress"]) == 2
        err = capsys.readouterr().err
        assert needle in err and err.count("\n") == 1, err
    assert not (tmp_path / "m").exists() and not (tmp_path / "g").exists()
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "pretrained-full.json").mkdir()     # the pair cannot be replaced
    assert main(["train", "--preset", "apg-full", "--out", "f", "--export", "bad",
                 "--no-progress"]) == 2
    assert "pretrained-full.json" in capsys.readouterr().err
    assert not (tmp_path / "f" / "checkpoint.pt").exists()


def test_a_preset_override_of_the_weights_is_term_by_term():
    c = preset("apg-full", weights={"tyre": 0.2})
    assert dataclasses.asdict(c.weights) == {"seat": 1.0, "rotation": 0.1,
                                             "deflection": 0.5, "tyre": 0.2}
    with pytest.raises(InputError, match="preset"):
        preset("apg-quarter")
