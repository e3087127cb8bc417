"""The half and full car against independent references.

- the batched RK4 step against solve_ivp (rtol 1e-10) on random actions and roads;
- undamped modal frequencies against an eigen-analysis of M⁻¹K built here by hand;
- reduction (a): a half car with I_y = m_s·a·b is two independent quarter cars
  (sprung masses m_s·b/L and m_s·a/L) on the front road and the same road L later;
- reduction (b): a full car on identical left and right roads with symmetric actions has
  zero roll and equals the half car with each axle's two corners summed.
"""

import dataclasses

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from suspensionlab.common.validation import InputError
from suspensionlab.controllers import ReplayController
from suspensionlab.roads import RoadProfile, road_from_spec
from suspensionlab.rollout import simulate
from suspensionlab.vehicle import QuarterCar, QuarterCarParams, car
from suspensionlab.vehicle.corner_car import FullCar, HalfCar
from suspensionlab.vehicle.full_car import FullCarParams
from suspensionlab.vehicle.half_car import SEED, HalfCarParams
from suspensionlab.vehicle.params import FULL_CAR_RANGES, HALF_CAR_RANGES


def _ivp_reference(model, state0, setting, x_r, dt):
    """solve_ivp through the steps with the setting and the road held per step."""
    g = model.geometry
    c_a, k_a = model._split(setting.reshape(-1, setting.shape[-1]))
    c_a = c_a.reshape(setting.shape[0], -1)
    k_a = k_a.reshape(setting.shape[0], -1)
    s = state0.copy()
    out = []
    for k in range(setting.shape[0]):
        sol = solve_ivp(lambda _t, z, k=k: car.derivatives(z, c_a[k], k_a[k], x_r[k], g),
                        (0.0, dt), s, rtol=1e-10, atol=1e-12)
        assert sol.success, f"the reference failed at step {k}: {sol.message}"
        s = sol.y[:, -1]
        out.append(s)
    return np.array(out)


@pytest.mark.parametrize("model", [HalfCar(), FullCar(FullCarParams(k_arb_f=8000.0,
                                                                     k_arb_r=4000.0))],
                         ids=["half", "full+arb"])
def test_step_matches_solve_ivp_with_random_actions(model):
    rng = np.random.default_rng(0)
    T, dt, C = 100, 0.01, model.n_corners
    road = road_from_spec("iso:E", rng, length=100.0)               # ISO E at 10 m/s
    x_r = np.stack([road.sample(10.0, dt, T, road.distance[0] - off)
                    for off in model.corner_offsets], axis=1)
    setting = model.actuator(rng.uniform(-1, 1, (T, model.n_actuators)))
    s0 = model.initial_state(x_r[:1])[0]
    ref = _ivp_reference(model, s0, setting, x_r, dt)
    s = s0[None].copy()
    got = []
    for k in range(T):
        s = model.step(s, setting[k:k + 1], x_r[k][None, :, None], None, dt)
        got.append(s[0])
    err = np.abs(np.array(got) - ref)
    D = model.geometry.n_dof
    assert err[:, :D + C].max() < 1e-6            # displacements [m, rad], as the quarter car
    assert err[:, D + C:].max() < 1e-4            # velocities [m/s, rad/s]


def _mass_stiffness(p: FullCarParams):
    """M and K of the undamped full car, coordinates [z, θ, φ, z_fl, z_fr, z_rl, z_rr]."""
    a, b, yf, yr = p.a, p.b, p.t_f / 2, p.t_r / 2
    pos = [(a, yf, p.k_sf, p.k_tf, p.m_wf), (a, -yf, p.k_sf, p.k_tf, p.m_wf),
           (-b, yr, p.k_sr, p.k_tr, p.m_wr), (-b, -yr, p.k_sr, p.k_tr, p.m_wr)]
    M = np.diag([p.m_s, p.I_y, p.I_x] + [m for *_, m in pos])
    K = np.zeros((7, 7))
    for c, (x, y, k, kt, _) in enumerate(pos):
        # Spring energy ½k(z − xθ + yφ − z_w)² (ISO 8855: pitch nose down, roll right side
        # down positive); tyre ½k_t z_w².
        e = np.zeros(7)
        e[:3] = (1.0, -x, y)
        e[3 + c] = -1.0
        K += k * np.outer(e, e)
        K[3 + c, 3 + c] += kt
    return M, K


def test_modal_frequencies_match_a_hand_built_eigen_analysis():
    p = dataclasses.replace(FullCarParams(), c_sf=0.0, c_sr=0.0, c_a_min=0.0)
    M, K = _mass_stiffness(p)
    ref = np.sort(np.sqrt(np.linalg.eigvals(np.linalg.solve(M, K)).real)) / (2 * np.pi)
    A = FullCar(p).linear_model()[0]
    lam = np.linalg.eigvals(A)
    got = np.sort(np.abs(lam.imag[lam.imag > 0])) / (2 * np.pi)
    np.testing.assert_allclose(got, ref, rtol=1e-9)
    # Heave, pitch and roll near 1–2 Hz; wheel hop near 12 Hz (CommonRoad vehicle 1).
    assert np.all((got[:3] > 0.8) & (got[:3] < 2.5)) and np.all(got[3:] > 10.0)


def _delayed(road: RoadProfile, L: float) -> RoadProfile:
    """The same profile L metres later (flat at its first height before)."""
    return RoadProfile(np.concatenate([[road.distance[0]], road.distance + L]),
                       np.concatenate([[road.height[0]], road.height]), name=road.name)


def test_half_car_with_dynamic_index_one_is_two_quarter_cars():
    p = dataclasses.replace(SEED, a=1.0, b=1.5, I_y=900.0 * 1.0 * 1.5)   # unequal axles
    L, speed, T = p.wheelbase, 10.0, 300
    road = road_from_spec("iso:D", np.random.default_rng(3), length=100.0)
    actions = np.random.default_rng(4).uniform(-1, 1, (1, T, 4))
    half = simulate(HalfCar(p), road, ReplayController(actions, "r"), steps=T, speed=speed,
                    substeps=4)
    z_f = half.z - p.a * half.theta                 # ISO 8855: pitch positive nose down
    z_r = half.z + p.b * half.theta
    for corner, m_b, r, z_c in ((0, p.m_s * p.b / L, road, z_f),
                                (1, p.m_s * p.a / L, _delayed(road, L), z_r)):
        qc = QuarterCarParams(m_b=m_b, m_w=45.0, k_b=15000.0, c_b=1500.0, k_w=150000.0)
        act = actions[:, :, 2 * corner:2 * corner + 2]
        rec = simulate(QuarterCar(qc), r, ReplayController(act, "r"), steps=T, speed=speed,
                       substeps=4)
        np.testing.assert_allclose(z_c, rec.x_b, rtol=0, atol=1e-9)
        np.testing.assert_allclose(half.signals[f"z_w_{'fr'[corner]}"], rec.x_w, rtol=0,
                                   atol=1e-9)


def test_full_car_on_equal_tracks_is_the_summed_half_car():
    fp = FullCarParams(k_arb_f=5000.0, k_arb_r=3000.0)      # bars do nothing without roll
    hp = HalfCarParams(m_s=fp.m_s, I_y=fp.I_y, a=fp.a, b=fp.b, m_wf=2 * fp.m_wf,
                       m_wr=2 * fp.m_wr, k_sf=2 * fp.k_sf, k_sr=2 * fp.k_sr, c_sf=2 * fp.c_sf,
                       c_sr=2 * fp.c_sr, k_tf=2 * fp.k_tf, k_tr=2 * fp.k_tr,
                       k_a_min=2 * fp.k_a_min, k_a_max=2 * fp.k_a_max,
                       c_a_min=2 * fp.c_a_min, c_a_max=2 * fp.c_a_max)
    road = road_from_spec("iso:C", np.random.default_rng(5), length=100.0)
    T = 300
    a = np.random.default_rng(6).uniform(-1, 1, (1, T, 4))            # (f, r) pairs
    full_actions = np.concatenate([a[..., :2], a[..., :2], a[..., 2:], a[..., 2:]], axis=-1)
    full = simulate(FullCar(fp), road, ReplayController(full_actions, "r"), steps=T,
                    speed=15.0, substeps=4)
    half = simulate(HalfCar(hp), road, ReplayController(a, "r"), steps=T, speed=15.0,
                    substeps=4)
    # Zero roll, to rounding (the initial fit of the body to the wheels is a least squares).
    assert np.abs(full.phi).max() < 1e-15 and np.abs(full.a_roll).max() < 1e-12
    np.testing.assert_allclose(full.z, half.z, rtol=0, atol=1e-9)
    np.testing.assert_allclose(full.theta, half.theta, rtol=0, atol=1e-9)
    np.testing.assert_allclose(full.a_b, half.a_b, rtol=0, atol=1e-7)


def test_bad_parameters_name_the_field():
    from suspensionlab.common.validation import InputError

    with pytest.raises(InputError, match="I_y"):
        HalfCarParams(I_y=0.0)
    with pytest.raises(InputError, match="k_arb_f"):
        FullCarParams(k_arb_f=-1.0)
    with pytest.raises(InputError, match="m_s = True"):
        FullCarParams(m_s=True)


@pytest.mark.parametrize("cls, ranges", [(HalfCarParams, HALF_CAR_RANGES),
                                         (FullCarParams, FULL_CAR_RANGES)])
def test_car_parameters_must_be_plausible(cls, ranges):
    """Every ranged field: its default inside, a value beyond either end refused naming it
    (a typo such as m_s = 1e-300 would otherwise simulate NaN)."""
    default = cls()
    for name, (lo, hi) in ranges.items():
        assert lo <= getattr(default, name) <= hi, name
        below = lo / 10 if lo > 0 else lo * 10 - 1 if lo < 0 else None  # 0: the >= 0 check
        for bad in (hi * 10 + 1, below) if below is not None else (hi * 10 + 1,):
            with pytest.raises(InputError, match=f"^{name} = .*plausible"):
                dataclasses.replace(default, **{name: bad})


def test_the_cli_refuses_an_implausible_car_parameter(capsys):
    from suspensionlab.cli import main

    assert main(["simulate", "--vehicle", "half", "--set", "m_s=1e-300"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "m_s = 1e-300" in err[0] and "plausible" in err[0], err
