"""Print the accuracy figures quoted in BENCHMARKS.md (same inputs as the tests).

1. The batched step against solve_ivp (rtol 1e-10, atol 1e-12): 10 s at dt = 0.01 s of
   the seed's class-E road (seed 42) with random piecewise-constant actions.
2. ISO 8608 fits: mean fitted G_d(n0) over 20 seeded 1 km roads per class, both generators.

Run: .venv/bin/python benchmarks/accuracy.py   (about 10 s)
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from suspensionlab.roads import ISO_CLASSES, paper_iso_road
from suspensionlab.roads.fit import fit_gd_n0
from suspensionlab.roads.iso8608 import iso8608_road
from suspensionlab.roads.paper import PAPER_DT
from suspensionlab.vehicle import PAPER, action_to_actuator, derivatives, step

DT = PAPER_DT


def integrator_errors() -> tuple[float, float]:
    """Max |error| of x_b [m] and of ẍ_b [m/s²] against solve_ivp."""
    rng = np.random.default_rng(42)
    x_r = paper_iso_road("E", rng).height[:1000]
    k_a, c_a = action_to_actuator(rng.uniform(-1, 1, (1000, 2)))
    y = np.array([x_r[0], x_r[0], 0.0, 0.0])
    s = y[None].copy()
    err_x, err_a = 0.0, 0.0
    for k in range(1000):
        def f(_t, z, k=k):
            return derivatives(z, k_a[k], c_a[k], x_r[k], PAPER)[0]
        a_ref = f(0.0, y)[2]
        y = solve_ivp(f, (0.0, DT), y, rtol=1e-10, atol=1e-12).y[:, -1]
        s, a = step(s, k_a[k:k + 1], c_a[k:k + 1], x_r[k:k + 1], PAPER, DT)
        err_x = max(err_x, abs(s[0, 0] - y[0]))
        err_a = max(err_a, abs(a[0] - a_ref))
    return err_x, err_a


def car_errors(model) -> tuple[float, float]:
    """Max displacement [m, rad] and velocity errors of a car's step against solve_ivp.

    1 s of ISO E at 10 m/s under each corner, random actions, as
    tests/test_vehicle_half_full_car.py.
    """
    from suspensionlab.roads import road_from_spec
    from suspensionlab.vehicle import car

    rng = np.random.default_rng(0)
    g, C, D = model.geometry, model.n_corners, model.geometry.n_dof
    road = road_from_spec("iso:E", rng, length=100.0)
    x_r = np.stack([road.sample(10.0, DT, 100, road.distance[0] - off)
                    for off in model.corner_offsets], axis=1)
    setting = model.actuator(rng.uniform(-1, 1, (100, model.n_actuators)))
    y = model.initial_state(x_r[:1])[0]
    s = y[None].copy()
    err = np.zeros(2 * (D + C))
    for k in range(100):
        c_a, k_a = setting[k, 0::2], setting[k, 1::2]
        def f(_t, z, k=k, c_a=c_a, k_a=k_a):
            return car.derivatives(z, c_a, k_a, x_r[k], g)
        y = solve_ivp(f, (0.0, DT), y, rtol=1e-10, atol=1e-12).y[:, -1]
        s = model.step(s, setting[k:k + 1], x_r[k][None, :, None], None, DT)
        err = np.maximum(err, np.abs(s[0] - y))
    return float(err[:D + C].max()), float(err[D + C:].max())


def fit_errors(method: str, n_harmonics: int | None) -> dict[str, float]:
    """Class → relative error of the mean fitted G_d(n0) over 20 roads of 1 km."""
    out = {}
    for i_class, letter in enumerate(ISO_CLASSES):
        fits = [fit_gd_n0(iso8608_road(letter, 1000.0, np.random.default_rng([i_class, i]),
                                       dx=0.05, method=method, n_harmonics=n_harmonics))
                for i in range(20)]
        out[letter] = float(np.mean(fits) / ISO_CLASSES[letter] - 1)
    return out


def main() -> None:
    err_x, err_a = integrator_errors()
    print(f"step vs solve_ivp, 10 s of paper:E with random actions: max |x_b error| "
          f"{err_x:.2e} m, max |ẍ_b error| {err_a:.2e} m/s²")
    from suspensionlab.vehicle.corner_car import FullCar, HalfCar
    from suspensionlab.vehicle.full_car import FullCarParams

    for model in (HalfCar(), FullCar(FullCarParams(k_arb_f=8000.0, k_arb_r=4000.0))):
        e_x, e_v = car_errors(model)
        print(f"{model.name} car step vs solve_ivp, 1 s of ISO E at 10 m/s with random "
              f"actions: max displacement error {e_x:.2e}, max velocity error {e_v:.2e}")
    for method, n_h in (("fft", None), ("harmonics", 200)):
        errs = fit_errors(method, n_h)
        cells = ", ".join(f"{c} {100 * e:+.2f} %" for c, e in errs.items())
        print(f"ISO 8608 fit, {method}: mean G_d(n0) error per class: {cells}")


if __name__ == "__main__":
    main()
