"""Every bad input is one line that names the culprit, exit 2, before any work.

The cases are the hostile-user audit's (issue 15), one row per case, by class: OS errors
from output paths, outputs checked before computing, problem size against memory,
messages that name the culprit, nothing implausible accepted.
"""

import errno
import json
import time

import numpy as np
import pytest

from suspensionlab.cli import main
from suspensionlab.common import limits

GIB = 2**30


@pytest.fixture
def ws(tmp_path, monkeypatch):
    """A work folder with a plain file `afile`, a folder `adir`, bad policy files and runs;
    the memory limit fixed at 8 GiB available so that size checks do not depend on the
    machine."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(limits, "available_memory", lambda: 10 * GIB)
    (tmp_path / "afile").write_text("")
    (tmp_path / "adir").mkdir()
    (tmp_path / "huge.csv").write_text("distance,height\n0,0\n1,1e300\n")
    _policy_files(tmp_path)
    for name, config in (("run_abc", {"actor_hidden": "abc"}), ("run_list", [1, 2]),
                         ("run_bool", {"w_v": True})):
        (tmp_path / name).mkdir()
        (tmp_path / name / "config.json").write_text(json.dumps(config))
    return tmp_path


def _policy_files(folder):
    from safetensors.numpy import save

    from suspensionlab.controllers.policy import FORMAT

    rng = np.random.default_rng(0)
    tensors = {"layers.0.weight": rng.normal(size=(4, 6)).astype(np.float32),
               "layers.0.bias": np.zeros(4, np.float32),
               "layers.1.weight": rng.normal(size=(2, 4)).astype(np.float32),
               "layers.1.bias": np.zeros(2, np.float32)}
    meta = {"format": FORMAT, "observation": "paper"}
    (folder / "scale.safetensors").write_bytes(save(tensors, {**meta, "obs_scale": "[1, 'x'"}))
    (folder / "scale2.safetensors").write_bytes(save(tensors, {**meta,
                                                               "obs_scale": '["a", 1]'}))
    bad = dict(tensors)
    bad["layers.1.weight"] = np.full((2, 4), np.nan, np.float32)
    (folder / "nan.safetensors").write_bytes(save(bad, meta))
    import torch

    state = {"hidden1.weight": torch.zeros(16, 6), "hidden1.bias": "abc",
             "hidden2.weight": torch.zeros(16, 16), "hidden2.bias": torch.zeros(16),
             "output.weight": torch.zeros(2, 16), "output.bias": torch.zeros(2)}
    torch.save(state, folder / "strings.PT")     # upper-case suffix: still the torch format


TRAIN = ["train", "--no-progress"]
CASES = [
    # --- user-caused OS errors on output paths (item 3) and outputs checked first (item 4)
    (["simulate", "--duration", "1", "--out", "afile/run.npz"], "afile is a file"),
    (["simulate", "--duration", "1", "--figures", "afile/run.png"], "afile is a file"),
    (["simulate", "--duration", "1", "--out", "adir"], "--out = 'adir': is a folder"),
    (["evaluate", "--controller", "passive", "--k", "1", "--figures", "afile"], "--figures"),
    (["evaluate", "--controller", "passive", "--k", "1", "--json", "adir"], "--json = 'adir'"),
    (["evaluate", "--controller", "passive", "--k", "1", "--json", "afile/x.json"], "afile"),
    (["reproduce", "--k", "1", "--out", "afile"], "--out = 'afile'"),
    (["compare", "--k", "1", "--controllers", "passive,oracle", "--cache-dir", "afile"],
     "--cache-dir = 'afile'"),
    (["compare", "--k", "1", "--controllers", "passive", "--json", "adir"], "--json"),
    ([*TRAIN, "--out", "afile"], "--out = 'afile'"),
    ([*TRAIN, "--out", "afile/run"], "afile is a file"),
    ([*TRAIN, "--out", "newrun", "--export", "afile"], "--export = 'afile'"),
    ([*TRAIN, "--resume", "afile"], "--resume = 'afile'"),
    # --- problem size against memory (item 4)
    (["simulate", "--speed", "1e12"], "--speed 1e+12"),
    (["simulate", "--duration", "1e9"], "--duration 1e+09"),
    (["simulate", "--substeps", "1000000000"], "--substeps 1000000000"),
    (["simulate", "--dt", "1e-7", "--duration", "10"], "--dt 1e-07"),
    ([*TRAIN, "--out", "newrun", "--envs", "1000000"], "envs = 1000000"),
    ([*TRAIN, "--out", "newrun", "--set", "buffer_size=1e12"], "buffer_size = 1000000000000"),
    ([*TRAIN, "--out", "newrun", "--set", "actor_hidden=[1000000000]"], "hidden widths"),
    # --- messages that name the culprit (item 5)
    (["simulate", "--seed", "-1"], "--seed = -1"),
    (["simulate", "--seed", str(2**70)], f"--seed = {2**70}"),
    ([*TRAIN, "--out", "newrun", "--seed", str(2**70)], f"seed = {2**70}"),
    ([*TRAIN, "--out", "newrun", "--set", "gamma=nan"], "gamma = nan"),
    ([*TRAIN, "--out", "newrun", "--set", "gamma=abc"], "gamma = 'abc'"),
    ([*TRAIN, "--out", "newrun", "--set", "actor_hidden=5"], "actor_hidden = 5"),
    ([*TRAIN, "--out", "newrun", "--set", "noise_schedule=3"], "noise_schedule = 3"),
    ([*TRAIN, "--out", "newrun", "--set", "obs_scale=[1, 'a']"], "obs_scale = 'a'"),
    ([*TRAIN, "--resume", "run_abc"], "run_abc/config.json: actor_hidden = 'abc'"),
    ([*TRAIN, "--resume", "run_list"], "run_list/config.json: holds a list"),
    (["evaluate", "--controller", "scale.safetensors", "--k", "1"], "scale.safetensors: metadata "
                                                                "obs_scale"),
    (["evaluate", "--controller", "scale2.safetensors", "--k", "1"], "scale2.safetensors: "
                                                                 "metadata obs_scale"),
    (["evaluate", "--controller", "nan.safetensors", "--k", "1"], "nan.safetensors: tensor "
                                                              "'layers.1.weight' holds 8 NaN"),
    (["evaluate", "--controller", "strings.PT", "--k", "1"], "strings.PT: tensor 'hidden1.bias'"),
    # --- nothing implausible accepted (item 6)
    ([*TRAIN, "--out", "newrun", "--set", "save_replay=maybe"], "save_replay = 'maybe'"),
    ([*TRAIN, "--out", "newrun", "--set", "w_v=True"], "w_v = True"),
    ([*TRAIN, "--out", "newrun", "--set", "episodes=2.5"], "episodes = 2.5"),
    ([*TRAIN, "--resume", "run_bool"], "run_bool/config.json: w_v = True"),
    (["simulate", "--road", "iso:1e300"], "G_d(n0) = 1e+300"),
    (["simulate", "--road", "iso:-1"], "G_d(n0) = -1.0"),
    (["simulate", "--road", "csv:huge.csv"], "huge.csv line 3: height 1e300 is out of range"),
]


@pytest.mark.parametrize(("argv", "needle"), CASES, ids=[" ".join(c[0])[:60] for c in CASES])
def test_bad_input_is_one_line_exit_2_before_any_work(ws, capsys, argv, needle):
    start = time.perf_counter()
    rc = main(argv)
    elapsed = time.perf_counter() - start
    captured = capsys.readouterr()
    err = captured.err.strip()
    assert rc == 2, (argv, captured.out[-500:], err[-2000:])
    assert err.count("\n") == 0 and err.startswith(f"suspensionlab {argv[0]}: error: "), err
    assert needle in err, err
    assert "Traceback" not in err and not captured.out.strip(), captured.out
    assert elapsed < 10, "refused only after working"
    assert not (ws / "newrun").exists()         # no folder left behind by bad input


def test_set_accepts_booleans_and_integral_floats(tmp_path):
    from suspensionlab.agents.ddpg.presets import preset
    from suspensionlab.commands.train import parse_set

    values = parse_set(["save_replay=false", "buffer_size=1e4", "actor_hidden=[8, 8]",
                        "minutes=None", "gamma=0.9"])
    assert values == {"save_replay": False, "buffer_size": 1e4, "actor_hidden": [8, 8],
                      "minutes": None, "gamma": 0.9}
    config = preset("paper", **values)
    assert config.save_replay is False and config.buffer_size == 10_000
    assert type(config.buffer_size) is int and config.actor_hidden == (8, 8)


@pytest.mark.parametrize(("exc", "line"), [
    (OSError(errno.EFBIG, "File too large", "big.npz"), "big.npz: File too large"),
    (OSError(errno.EXDEV, "Invalid cross-device link", "a.tmp", None, "b.pt"),
     "a.tmp: Invalid cross-device link -> b.pt"),
    (FileNotFoundError("policy file not found: x.safetensors\nmore"),
     "policy file not found: x.safetensors"),
])
def test_os_errors_become_one_line_exit_2(monkeypatch, capsys, exc, line):
    import suspensionlab.commands.simulate as simulate

    def fail(args):
        raise exc

    monkeypatch.setitem(simulate.COMMANDS, "simulate", (*simulate.COMMANDS["simulate"][:2], fail))
    assert main(["simulate"]) == 2
    assert capsys.readouterr().err == f"suspensionlab simulate: error: {line}\n"


def test_internal_bugs_keep_their_traceback(monkeypatch):
    import suspensionlab.commands.simulate as simulate

    def bug(args):
        raise ZeroDivisionError("a bug")

    monkeypatch.setitem(simulate.COMMANDS, "simulate", (*simulate.COMMANDS["simulate"][:2], bug))
    with pytest.raises(ZeroDivisionError):
        main(["simulate"])
