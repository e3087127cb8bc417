"""Preview sensing (`actuation.preview`): where the samples are, and the sensor's errors.

References: the road profile's own linear interpolation (np.interp on its samples) at
the stated distances ahead; the error model's definition (bias, i.i.d. Gaussian noise,
range limit); the historical preview (road-grid rows t + j·dt), bit for bit.
"""

import numpy as np
import pytest

from suspensionlab.actuation.preview import PreviewModel
from suspensionlab.common.validation import InputError
from suspensionlab.controllers.preview_lqr import PreviewLQR
from suspensionlab.controllers.previewed import WithPreview, with_preview
from suspensionlab.envs import EnvConfig, SuspensionEnv, SuspensionVectorEnv
from suspensionlab.roads import RoadProfile, paper_iso_road
from suspensionlab.roads.paper import PAPER_DT
from suspensionlab.rollout import simulate
from suspensionlab.rollout.observations import layout
from suspensionlab.vehicle.corner_car import HalfCar

PREVIEW = layout("preview:8")["preview"]


class Recorder:
    """A deterministic, active controller that keeps every observation it is given."""

    name = "recorder"

    def __init__(self, observation: str = "preview:8", corners: int = 1) -> None:
        self.observation = observation
        self.corners = corners
        self.seen: list[np.ndarray] = []

    def reset(self, n, rng=None):
        self.seen = []

    def act(self, obs):
        self.seen.append(np.array(obs))
        s = np.tanh(obs[:, :6].sum(axis=1) * 3.0)
        return np.tile(np.stack([s, -0.5 * s], axis=1), self.corners)


def _road(seed=0, length=30.0):
    """An irregularly sampled random road: interpolation between its samples matters."""
    rng = np.random.default_rng(seed)
    x = np.cumsum(rng.uniform(0.005, 0.05, int(length / 0.02)))
    return RoadProfile(x - x[0], 0.02 * rng.standard_normal(x.size), name="irregular")


def _seen(controller, roads, preview=None, steps=40, speed=1.7, substeps=1, model=None):
    controller = Recorder() if controller is None else controller
    rec = simulate(model, roads, controller, dt=PAPER_DT, steps=steps, speed=speed,
                   substeps=substeps, preview=preview)
    return np.stack(controller.seen, axis=1), rec          # (K, steps, d)


def test_error_free_specs_equal_the_historical_preview_bit_for_bit():
    roads = [paper_iso_road("E", np.random.default_rng(s)) for s in range(3)]
    ref, rec_ref = _seen(Recorder(), roads, None, speed=1.0)
    for spec in (PreviewModel(), PreviewModel(noise=0.0, bias=0.0, range=None)):
        obs, rec = _seen(Recorder(), roads, spec, speed=1.0)
        np.testing.assert_array_equal(obs, ref)
        np.testing.assert_array_equal(rec.a_b_dense, rec_ref.a_b_dense)
    # and the historical preview is the road j·dt ahead, relative to the road under the wheel
    x_r = np.stack([r.height_at(1.0 * PAPER_DT * np.arange(60)) for r in roads])
    want = np.stack([x_r[:, k + 1:k + 9] - x_r[:, k:k + 1] for k in range(40)], axis=1)
    np.testing.assert_allclose(ref[:, :, PREVIEW], want, rtol=0, atol=1e-15)


def test_profile_sampling_at_one_step_spacing_equals_the_grid():
    """The table path (a spacing given) and the grid path agree where both apply."""
    roads = [_road(1), _road(2)]
    grid, _ = _seen(Recorder(), roads, None, substeps=3)
    table, _ = _seen(Recorder(), roads, PreviewModel(spacing=PAPER_DT), substeps=3)
    np.testing.assert_allclose(table, grid, rtol=0, atol=1e-14)


@pytest.mark.parametrize("speed", [0.6, 1.7, 13.0])
def test_distance_samples_are_the_road_height_at_those_distances(speed):
    roads = [_road(3, 60.0), _road(4, 60.0)]
    spacing = 0.037
    obs, _ = _seen(Recorder(), roads, PreviewModel(basis="distance", spacing=spacing),
                   speed=speed, substeps=4, steps=30)
    k = np.arange(30)[:, None]
    for i, road in enumerate(roads):
        here = road.height_at(speed * PAPER_DT * k)
        ahead = road.height_at(speed * PAPER_DT * k + spacing * np.arange(1, 9))
        np.testing.assert_allclose(obs[i][:, PREVIEW], ahead - here, rtol=0, atol=1e-15)


def test_a_rear_wheel_previews_its_own_road():
    """Half car: the rear corner's samples are the same distances ahead of the rear axle."""
    model = HalfCar()
    road = _road(5, 40.0)
    spacing, v = 0.05, 2.0
    obs, _ = _seen(Recorder("preview:8", 2), [road], PreviewModel(basis="distance",
                                                               spacing=spacing),
                   model=model, speed=v, steps=10)
    block = layout("preview:8", model.n_states, model.n_corners)["preview"]
    p = obs[0][:, block].reshape(10, 2, 8)                     # corner-major
    k = np.arange(10)[:, None]
    for c, off in enumerate(model.corner_offsets):
        x = v * PAPER_DT * k - off
        want = road.height_at(x + spacing * np.arange(1, 9)) - road.height_at(x)
        np.testing.assert_allclose(p[:, c], want, rtol=0, atol=1e-15)


def test_noise_and_bias_statistics():
    flat = RoadProfile(np.array([0.0, 100.0]), np.zeros(2), name="flat")
    spec = PreviewModel(noise=0.004, bias=0.0015, seed=3)
    obs, rec = _seen(Recorder(), [flat] * 4, spec, steps=600)
    e = obs[:, :, PREVIEW]                                   # the true preview is 0
    n = e.size                                                # 19 200 samples
    # mean within 4 standard errors, std within 4 of its standard error σ/sqrt(2n)
    assert abs(e.mean() - 0.0015) < 4 * 0.004 / np.sqrt(n)
    assert abs(e.std() - 0.004) < 4 * 0.004 / np.sqrt(2 * n)
    # independent across samples and steps: correlations within 4/sqrt(n) of 0
    d = e - e.mean()
    lag_j = np.mean(d[..., 1:] * d[..., :-1]) / d.var()
    lag_t = np.mean(d[:, 1:] * d[:, :-1]) / d.var()
    assert abs(lag_j) < 4 / np.sqrt(n) and abs(lag_t) < 4 / np.sqrt(n)
    # the record is the true road: no error there
    np.testing.assert_array_equal(rec.x_r, 0.0)


def test_same_seed_same_numbers_other_seed_other_numbers():
    roads = [_road(6), _road(7)]
    a, _ = _seen(Recorder(), roads, PreviewModel(noise=0.01, seed=5))
    b, _ = _seen(Recorder(), roads, PreviewModel(noise=0.01, seed=5))
    c, _ = _seen(Recorder(), roads, PreviewModel(noise=0.01, seed=6))
    np.testing.assert_array_equal(a, b)
    assert np.abs(a[:, :, PREVIEW] - c[:, :, PREVIEW]).min() > 0
    np.testing.assert_array_equal(a[:, 0, :6], c[:, 0, :6])   # only the preview is noisy


@pytest.mark.parametrize("beyond", ["zero", "hold"])
def test_range_limit(beyond):
    roads = [_road(8)]
    v, R = 2.0, 0.09                   # samples 0.02 m apart: j = 1..4 seen, 5..8 not
    truth, _ = _seen(Recorder(), roads, None, speed=v)
    obs, _ = _seen(Recorder(), roads, PreviewModel(range=R, beyond=beyond), speed=v)
    p, q = obs[0][:, PREVIEW], truth[0][:, PREVIEW]
    np.testing.assert_array_equal(p[:, :4], q[:, :4])
    want = 0.0 if beyond == "zero" else q[:, 3:4]
    np.testing.assert_array_equal(p[:, 4:], np.broadcast_to(want, p[:, 4:].shape))
    # a range shorter than the first sample: nothing is seen, both modes read 0
    none, _ = _seen(Recorder(), roads, PreviewModel(range=0.01, beyond=beyond), speed=v)
    np.testing.assert_array_equal(none[0][:, PREVIEW], 0.0)


def test_envs_single_and_vector_agree_with_a_noisy_distance_preview():
    kw = dict(config="paper", observation="preview:6", max_steps=20, preview_basis="distance",
              preview_spacing=0.03, preview_noise=0.002, preview_range=0.15)
    venv = SuspensionVectorEnv(3, **kw)
    obs_v, _ = venv.reset(seed=11)
    act = np.tile([[0.3, -0.2]], (3, 1)).astype(np.float32)
    steps_v = [venv.step(act)[0] for _ in range(5)]
    for i in range(3):
        env = SuspensionEnv(**kw)
        obs, _ = env.reset(seed=11 + i)
        np.testing.assert_array_equal(obs, obs_v[i])
        for k in range(5):
            np.testing.assert_array_equal(env.step(act[i])[0], steps_v[k][i])
    # the range: sample 6 is 0.18 m ahead, beyond 0.15 m: it reads 0
    assert np.all(steps_v[-1][:, -1] == 0.0)


def test_error_free_env_draws_no_extra_numbers():
    """Zero noise: the episodes (roads) are those of an env without the preview fields."""
    a = SuspensionEnv("paper", observation="preview:5", max_steps=10)
    b = SuspensionEnv("paper", observation="preview:5", max_steps=10, preview_bias=0.01)
    oa, _ = a.reset(seed=4)
    ob, _ = b.reset(seed=4)
    for _ in range(3):
        a.reset()
        b.reset()
    oa, ob = a.step(np.zeros(2))[0], b.step(np.zeros(2))[0]
    np.testing.assert_allclose(ob[6:] - oa[6:], 0.01, atol=1e-7)


def test_bad_preview_specs_are_input_errors():
    for kw in (dict(basis="space"), dict(basis="distance"), dict(spacing=0.0),
               dict(noise=-1.0), dict(noise=float("nan")), dict(bias=float("inf")),
               dict(range=0.0), dict(beyond="last"), dict(seed=-1), dict(spacing=True)):
        with pytest.raises(InputError):
            PreviewModel(**kw)
    with pytest.raises(InputError, match="preview_spacing"):
        EnvConfig(preview_basis="distance")
    # the model-based preview laws read sample j as x_r(t + j·dt): only the time grid
    with pytest.raises(InputError, match="model-based"):
        with_preview(PreviewLQR(n_preview=5), PreviewModel(basis="distance", spacing=0.01))
    with pytest.raises(InputError, match="preview observation"):
        WithPreview(Recorder("paper"), PreviewModel(noise=0.1))
    assert with_preview(Recorder("paper"), PreviewModel(noise=0.1)).observation == "paper"


def test_a_preview_law_gets_the_noisy_preview_and_the_metrics_the_true_road():
    road = paper_iso_road("E", np.random.default_rng(2))
    exact = simulate(None, [road], PreviewLQR(n_preview=20), steps=200)
    noisy = simulate(None, [road], with_preview(PreviewLQR(n_preview=20),
                                                PreviewModel(noise=0.01, seed=1)), steps=200)
    np.testing.assert_array_equal(noisy.x_r, exact.x_r)
    assert np.abs(noisy.c_a - exact.c_a).max() > 1.0          # it acted on the error


def test_cli_preview_options(tmp_path, capsys):
    from suspensionlab.cli import main

    out = tmp_path / "rec.npz"
    args = ["simulate", "--road", "paper:E", "--duration", "0.5", "--controller", "preview-lqr",
            "--out", str(out)]
    assert main(args) == 0
    exact = np.load(out)
    assert main(args + ["--preview-noise", "0.01", "--preview-seed", "2"]) == 0
    noisy = np.load(out)
    np.testing.assert_array_equal(noisy["x_r"], exact["x_r"])
    assert np.abs(noisy["c_a"] - exact["c_a"]).max() > 1.0
    capsys.readouterr()
    assert main(args + ["--preview-basis", "distance"]) == 2       # no spacing given
    assert "--preview-spacing = None" in capsys.readouterr().err
