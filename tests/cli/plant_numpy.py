"""The plant with any rotor layout against an independent numpy implementation.

Runs the GoogleTest PlantExport.Derivatives, which writes vehicles (quad_x, quad_plus, hexa_x,
hexa_plus, octo_x with the thrust-lag and the rotor-speed motor models, and a custom hexa with
off-plane hubs, canted axes, unequal rotors, asymmetric lag, the command-following reaction torque
and every rotor-aerodynamic term), random states, inputs, winds, the clip allocation's rotor
commands and the plant's derivative. This script rebuilds the allocation matrix from the rotor
list, the pseudo-inverse with numpy.linalg.pinv, and the derivative of eq. (1) from the model's
definition (vehicle.hpp), written here from the formulas and not from the C++ code.

Tolerance: every component within 1e-12 of the size of the terms it is made of (so the rotor-speed
rate (omega_cmd - omega)/tau, ~1e5 rad/s^2, is compared relative to omega/tau).
"""
import os
import subprocess
import sys
import tempfile

import numpy as np


def read(path):
    vehicles = []
    cur = None
    case = None
    with open(path) as f:
        for line in f:
            tok = line.split()
            if not tok:
                continue
            key, vals = tok[0], [float(v) for v in tok[1:]]
            if key == "vehicle":
                cur = {"n": int(vals[0]), "speed": vals[1] == 1, "react_cmd": vals[2] == 1,
                       "rotors": [], "cases": []}
                vehicles.append(cur)
            elif key == "mass":
                cur["m"], cur["g"], cur["c_lin"] = vals
            elif key == "inertia":
                cur["J"] = np.array(vals).reshape(3, 3, order="F")
            elif key == "aero":
                cur["aero"] = vals
            elif key == "rotor":
                cur["rotors"].append(vals)
            elif key == "state":
                case = {"x": np.array(vals)}
                cur["cases"].append(case)
            else:
                case[key] = np.array(vals)
    return vehicles


def rotation(q):
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def model(v):
    rot = np.array(v["rotors"])
    r, a, s, c = rot[:, 0:3], rot[:, 3:6], rot[:, 6], rot[:, 7]
    kf, fmax, fmin, tau_up, tau_down = rot[:, 8], rot[:, 9], rot[:, 10], rot[:, 11], rot[:, 12]
    # Column i: thrust along -b3, moment of the force, reaction torque -s c a.
    B = np.vstack([-a[:, 2], (np.cross(r, a) - (s * c)[:, None] * a).T])
    return dict(r=r, a=a, s=s, c=c, kf=kf, fmax=fmax, fmin=fmin, tau_up=tau_up,
                tau_down=tau_down, B=B, Bp=np.linalg.pinv(B))


def derivative(v, md, x, cmd, wind):
    n = v["n"]
    p, vel, q, w = x[0:3], x[3:6], x[6:10], x[10:13]
    xr = x[13:13 + n]
    R = rotation(q)
    f = md["kf"] * xr ** 2 if v["speed"] else xr
    omega_rot = xr if v["speed"] else (np.sqrt(f / md["kf"]) if np.all(md["kf"] > 0) else None)
    F_B = (f[:, None] * md["a"]).sum(axis=0)
    react = cmd if v["react_cmd"] else f
    tau = (f[:, None] * np.cross(md["r"], md["a"])).sum(axis=0) \
        - ((react * md["s"] * md["c"])[:, None] * md["a"]).sum(axis=0)
    # Disturbance: linear drag c (w - v) in N.
    d_f = v["c_lin"] * (wind - vel)
    kd, kz, kh, kflap = v["aero"][0:4]
    cD = np.array(v["aero"][4:7])
    u = R.T @ (vel - wind)
    F_aero = -cD * u * np.linalg.norm(u)
    M_aero = np.zeros(3)
    if kd or kz or kh or kflap:
        for i in range(n):
            ui = u + np.cross(w, md["r"][i])
            ai = md["a"][i]
            upar = ui.dot(ai) * ai
            uperp = ui - upar
            Fi = -omega_rot[i] * (kd * uperp + kz * upar) + kh * uperp.dot(uperp) * ai
            F_aero += Fi
            M_aero += np.cross(md["r"][i], Fi) - kflap * omega_rot[i] * np.cross(ui, ai)
    m, g, J = v["m"], v["g"], v["J"]
    dx = np.zeros_like(x)
    scale = np.ones_like(x)
    dx[0:3] = vel
    scale[0:3] = np.abs(vel).max() + 1
    force = d_f + R @ F_B + R @ F_aero
    dx[3:6] = g * np.array([0, 0, 1.0]) + force / m
    scale[3:6] = g + (np.abs(d_f).max() + np.abs(F_B).max() + np.abs(F_aero).max()) / m
    qw = np.array([0.0, *w])
    prod = np.array([q[0] * qw[0] - q[1:].dot(qw[1:]),
                     *(q[0] * qw[1:] + qw[0] * q[1:] + np.cross(q[1:], qw[1:]))])
    dx[6:10] = 0.5 * prod + 0.5 * (1.0 - q.dot(q)) * q
    scale[6:10] = np.abs(w).max() + 1
    Jw = J @ w
    dx[10:13] = np.linalg.solve(J, tau + M_aero - np.cross(w, Jw))
    Jinv = np.linalg.inv(J)
    scale[10:13] = np.abs(Jinv).max() * (np.abs(tau).max() + np.abs(M_aero).max()
                                         + np.abs(w).max() * np.abs(Jw).max()) + 1
    if v["speed"]:
        w_cmd = np.sqrt(cmd / md["kf"])
        tau_m = np.where(w_cmd >= xr, md["tau_up"], md["tau_down"])
        dx[13:] = (w_cmd - xr) / tau_m
        scale[13:] = np.maximum(w_cmd, xr) / tau_m + 1
    else:
        tau_m = np.where(cmd >= xr, md["tau_up"], md["tau_down"])
        dx[13:] = (cmd - xr) / tau_m
        scale[13:] = np.maximum(cmd, xr) / tau_m + 1
    return dx, scale


def main():
    tests = sys.argv[1]
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "plant.txt")
        env = dict(os.environ, DOBIBS_PLANT_EXPORT=path)
        subprocess.run([tests, "--gtest_filter=PlantExport.*"], check=True, env=env,
                       stdout=subprocess.DEVNULL)
        vehicles = read(path)
    worst_dx = worst_cmd = 0.0
    cases = 0
    for v in vehicles:
        md = model(v)
        for c in v["cases"]:
            T, tau = c["input"][0], c["input"][1:]
            cmd = np.clip(md["Bp"] @ np.array([T, *tau]), md["fmin"], md["fmax"])
            worst_cmd = max(worst_cmd, np.abs(cmd - c["command"]).max() / (np.abs(cmd).max() + 1))
            dx, scale = derivative(v, md, c["x"], c["command"], c["wind"])
            worst_dx = max(worst_dx, (np.abs(dx - c["derivative"]) / scale).max())
            cases += 1
    print(f"{len(vehicles)} vehicles, {cases} states: worst derivative difference "
          f"{worst_dx:.2e} (relative to the size of its terms), worst clip command "
          f"difference {worst_cmd:.2e} (relative)")
    ok = cases >= 200 and worst_dx <= 1e-12 and worst_cmd <= 1e-12
    print("PASS" if ok else "FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
