"""Golden trajectories of an independent vehicle model for engine/tests/engine/agv_commonroad.rs.

The reference is the single-track model ("ST") of the CommonRoad vehicle models
(Althoff & Würsching, "CommonRoad: Vehicle Models", 2020; PyPI package
commonroad-vehicle-models, pinned in requirements.txt), given ccmt's 2009 Lincoln MKS
parameters read from assets/vehicles/lincoln-mks-2009.toml, and integrated by SciPy's
DOP853 at tolerances of 1e-12. It writes two CSV files next to this script:

  commonroad_braking.csv     straight braking at 0.8 g from 15 m/s to rest
  commonroad_steer_ramp.csv  15 m/s, steer ramped from 0 to 0.005 rad over 0.5 s, held to 3 s

How to regenerate (the CSV files are committed; CI needs no Python):

  python3 -m venv /tmp/crvenv
  /tmp/crvenv/bin/pip install -r tests/reference/requirements.txt
  /tmp/crvenv/bin/python tests/reference/commonroad_reference.py

The model differences the Rust test allows for: CommonRoad's ST has one linear tire for both
axles (cornering stiffness mu*C_S per unit load), so the Rust side uses the front cornering
stiffness per unit load on both axles and scales it by 9.81/9.80665 (CommonRoad's g); it has no
drag or rolling resistance (the Rust side turns them off) and holds its speed exactly under
zero acceleration (the Rust side holds u with a high-gain traction law).
"""

import csv
import math
import pathlib
import tomllib

import numpy as np
from scipy.integrate import solve_ivp
from vehiclemodels.parameters_vehicle2 import parameters_vehicle2
from vehiclemodels.vehicle_dynamics_st import vehicle_dynamics_st

HERE = pathlib.Path(__file__).resolve().parent
ASSET = HERE.parent.parent / "assets" / "vehicles" / "lincoln-mks-2009.toml"

# The cases; engine/tests/engine/agv_commonroad.rs uses the same numbers.
V0 = 15.0  # m/s
BRAKE_DECEL = 0.8 * 9.80665  # m/s^2
STEER_MAX = 0.005  # rad
RAMP_TIME = 0.5  # s
STEER_DURATION = 3.0  # s
SAMPLE = 0.05  # s between rows


def lincoln_parameters():
    with open(ASSET, "rb") as f:
        doc = tomllib.load(f)["parameters"]
    value = lambda k: float(doc[k]["value"])
    p = parameters_vehicle2()  # a complete parameter object, overwritten below
    length = value("wheelbase")
    front = value("front_weight_fraction")
    p.m = value("mass")
    p.I_z = value("yaw_inertia")
    p.a = length * (1.0 - front)  # CG to front axle
    p.b = length * front  # CG to rear axle
    p.h_s = value("cg_height")
    mu = value("mu")
    p.tire.p_dy1 = mu
    # C_S = -p_ky1 / p_dy1 and the model multiplies by mu again: mu*C_S = stiffness per load.
    p.tire.p_ky1 = -value("cornering_stiffness_front")
    p.steering.min = -value("max_steer")
    p.steering.max = value("max_steer")
    p.steering.v_min = -1.0
    p.steering.v_max = 1.0
    p.longitudinal.a_max = 11.5
    p.longitudinal.v_min = 0.0
    p.longitudinal.v_max = 100.0
    p.longitudinal.v_switch = 100.0
    return p


def braking(p):
    stop = lambda t, x: x[3]
    stop.terminal = True
    stop.direction = -1
    rhs = lambda t, x: vehicle_dynamics_st(x, [0.0, -BRAKE_DECEL], p)
    t_end = 3.0
    times = np.round(np.arange(0.0, t_end + 1e-9, SAMPLE), 10)
    sol = solve_ivp(rhs, (0.0, t_end), [0, 0, 0, V0, 0, 0, 0], method="DOP853",
                    rtol=1e-12, atol=1e-12, events=stop, dense_output=True)
    t_stop = sol.t_events[0][0] if len(sol.t_events[0]) else t_end
    rest = sol.sol(t_stop)
    rows = []
    for t in times:
        x = sol.sol(t) if t <= t_stop else rest
        v = x[3] if t <= t_stop else 0.0
        rows.append([t, x[0], max(v, 0.0)])
    return rows, t_stop


def steer_ramp(p):
    rate = STEER_MAX / RAMP_TIME
    times = np.round(np.arange(0.0, STEER_DURATION + 1e-9, SAMPLE), 10)
    x0 = [0, 0, 0, V0, 0, 0, 0]
    ramp = solve_ivp(lambda t, x: vehicle_dynamics_st(x, [rate, 0.0], p), (0.0, RAMP_TIME), x0,
                     method="DOP853", rtol=1e-12, atol=1e-12, dense_output=True)
    hold = solve_ivp(lambda t, x: vehicle_dynamics_st(x, [0.0, 0.0], p),
                     (RAMP_TIME, STEER_DURATION), ramp.y[:, -1], method="DOP853",
                     rtol=1e-12, atol=1e-12, dense_output=True)
    rows = []
    for t in times:
        x = ramp.sol(t) if t <= RAMP_TIME else hold.sol(t)
        # x = [x, y, steer, speed, yaw, yaw rate, side slip angle]
        rows.append([t, x[0], x[1], x[4], x[5], x[6], x[3], x[2]])
    return rows


def write(name, header, rows, note):
    with open(HERE / name, "w", newline="") as f:
        f.write(f"# {note}\n")
        w = csv.writer(f, lineterminator="\n")
        w.writerow(header)
        for r in rows:
            w.writerow([repr(float(v)) for v in r])


def main():
    p = lincoln_parameters()
    rows, t_stop = braking(p)
    write("commonroad_braking.csv", ["t", "x", "speed"], rows,
          f"CommonRoad ST (commonroad-vehicle-models 3.0.2), braking at {BRAKE_DECEL} m/s^2 "
          f"from {V0} m/s; stops at t = {float(t_stop)!r} s; made by commonroad_reference.py")
    write("commonroad_steer_ramp.csv", ["t", "x", "y", "psi", "yaw_rate", "beta", "speed", "steer"],
          steer_ramp(p),
          f"CommonRoad ST (commonroad-vehicle-models 3.0.2), {V0} m/s, steer 0 to {STEER_MAX} rad "
          f"over {RAMP_TIME} s then held; made by commonroad_reference.py")
    print("stop time", t_stop, "closed form", V0 / BRAKE_DECEL)


if __name__ == "__main__":
    main()
