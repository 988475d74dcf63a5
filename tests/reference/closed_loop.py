"""Closed-loop reference traces from an independent solver.

The plant and the residual generators written again from the project's specification (SPEC §2
vehicle and CACC, §3 power path and BMS, §4 single particle model, §5 leader, §6 residual
generators, §7 defenders) in Python with numpy/scipy — not translated from the Rust — and
integrated by scipy's adaptive DOP853 at rtol 1e-12. The integration restarts at every
defender sample (T_s = 0.1 s, which is also the communication step at which the attack inputs
change) and every leader kink (the 1 Hz drive-cycle breakpoints); the algebraic power loop is
solved inside every right-hand-side evaluation by its own bracketing root finder (brentq).

What the FMU and this solver share is the *semi-discrete* model: the same equations, the same
M = 20 finite-volume shells per particle (SPEC §4: volume-weighted shells, face fluxes
−D ∂c/∂r, the boundary flux j/F on the outer face; the surface value from the quadratic through
the two outer shell centres with the boundary slope), so the only difference left is the time
integration: the FMU's fixed-step RK4 against this adaptive solution.

Writes tests/reference/closed_loop/<case>/ in the FMI cross-check layout (SecureCaev_in.csv,
SecureCaev_ref.csv, SecureCaev_ref.opt, start_values.json) plus provenance.json, which also
holds this solver's own error (the same run at a 100× looser tolerance, rtol 1e-10). Regenerate:

    python tests/reference/closed_loop.py [CASE ...]
    caev verify --loop --convergence      # the FMU's RK4 error by step halving -> tolerance.json
"""

import json
import math
import platform
import sys
import time
from pathlib import Path

import numpy as np
import scipy
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

HERE = Path(__file__).resolve().parent
ROOT = HERE / "closed_loop"
CYCLE = HERE.parent.parent / "fmu-src" / "core" / "src" / "cycles" / "us06.csv"

# --- SPEC §2: vehicle and CACC (paper Table 1), τ = h -------------------------------------------
H, KP, KD, DR = 0.6, 0.7, 1.0, 5.0
TAU = H
# --- SPEC §3: power path -------------------------------------------------------------------------
KAPPA, KB = 10.0, 0.1
I_DIS, I_CH = 30.0, 15.0  # BMS current window (on by default)
V_MIN, V_MAX = 2.8, 4.2
# --- SPEC §4: Ramadass 2004 cell -----------------------------------------------------------------
F_C, R_GAS, T_K = 96485.33, 8.314, 298.15
AREA, CE = 0.057 * 1.060692, 1000.0
ANODE = dict(R=2.0e-6, D=3.9e-14, cmax=30555.0, L=88e-6, eps=0.49, c0=22610.7, mref=4.854e-6, sign=+1.0)
CATHODE = dict(R=2.0e-6, D=1.0e-14, cmax=51555.0, L=80e-6, eps=0.59, c0=25777.5, mref=2.252e-6, sign=-1.0)
M = 20
# --- SPEC §6, §7: residual generators and defender -----------------------------------------------
LAMBDA = 1.0 / TAU  # motion-estimator pole
OBS_GAIN = 0.05  # battery-observer voltage injection ℓ [1/(V·s)]
TS = 0.1  # defender sample time
A_MIN, A_MAX = -10.0, 10.0
STOP = 600.0
OUT_EVERY = 5  # outputs every 5 samples = 0.5 s
THERMAL = 2.0 * R_GAS * T_K / F_C


class Electrode:
    """One particle on M equal-width spherical shells (finite volumes)."""

    def __init__(self, p):
        self.p = p
        R, D = p["R"], p["D"]
        self.delta = R / M
        # Shell i spans [iΔ, (i+1)Δ]; its volume is (4π/3)Δ³((i+1)³ − i³). Face k (radius kΔ)
        # has area 4π(kΔ)² and carries the outward flux −D (c_k − c_{k−1})/Δ.
        vol = np.array([(i + 1) ** 3 - i**3 for i in range(M)], dtype=float)
        self.weight = vol / M**3
        A = np.zeros((M, M))
        for k in range(1, M):  # interior face between shells k−1 and k
            g = D * k**2 / (self.delta**2)  # area·D/Δ per (4π/3 Δ³)/3
            A[k - 1, k - 1] -= 3 * g / vol[k - 1]
            A[k - 1, k] += 3 * g / vol[k - 1]
            A[k, k] -= 3 * g / vol[k]
            A[k, k - 1] += 3 * g / vol[k]
        self.A = A
        # Outer face (radius R = MΔ): molar flux density q = j/F outward.
        self.b = np.zeros(M)
        self.b[M - 1] = -3.0 * M**2 / (self.delta * vol[M - 1])
        a_s = 3.0 * p["eps"] / R
        self.j_per_amp = p["sign"] / (a_s * AREA * p["L"])

    def flux(self, current):
        return self.j_per_amp * current / F_C

    def surface(self, c, current):
        """Quadratic through the outer two shell centres (r = R − 3Δ/2, R − Δ/2) with slope
        ∂c/∂r(R) = −q/D at r = R, evaluated at r = R."""
        slope = -self.flux(current) / self.p["D"] * self.delta  # Δ·∂c/∂r
        c1, c2 = c[M - 1], c[M - 2]
        # q(x) = s + slope·x + k x², x = (r − R)/Δ: q(−½) = c1, q(−3/2) = c2.
        k = 0.5 * (slope - (c1 - c2))
        return c1 + 0.5 * slope - 0.25 * k

    def rate(self, c, current):
        return self.A @ c + self.b * self.flux(current)

    def eta(self, cs, current):
        i0 = self.p["mref"] * math.sqrt(CE * cs * (self.p["cmax"] - cs))
        return THERMAL * math.asinh(self.j_per_amp * current / (2.0 * i0))


def u_n(th):
    return (0.7222 + 0.1387 * th + 0.029 * th**0.5 - 0.0172 / th + 0.0019 / th**1.5
            + 0.2808 * math.exp(0.9 - 15.0 * th) - 0.7984 * math.exp(0.4465 * th - 0.4108))


def u_p(th):
    y = 1.13 * th
    num = -4.656 + 88.669 * y**2 - 401.119 * y**4 + 342.909 * y**6 - 462.471 * y**8 + 433.434 * y**10
    den = -1.0 + 18.933 * y**2 - 79.532 * y**4 + 37.311 * y**6 - 73.083 * y**8 + 95.96 * y**10
    return num / den


NEG, POS = Electrode(ANODE), Electrode(CATHODE)


class OutOfRange(Exception):
    pass


def voltage(cn, cp, current):
    """SPEC §4: V = U_p − U_n + η_p − η_n (R_f = 0) at the surfaces under `current`."""
    sn, sp = NEG.surface(cn, current), POS.surface(cp, current)
    tn, tp = sn / ANODE["cmax"], sp / CATHODE["cmax"]
    if not (0.0 < tn < 1.0 and 0.0 < tp < 1.0):
        raise OutOfRange
    return u_p(tp) - u_n(tn) + POS.eta(sp, current) - NEG.eta(sn, current), sn, sp


def solve_power(cn, cp, p_req, di, alpha):
    """SPEC §3 with the BMS current window: α·I + V(I)(I + ΔI) = P_req (α = 0 ideal, 1/K_b
    literal), its physical root the first sign change going outward from I = −ΔI (zero sensed
    power). The BMS keeps I in [−I_ch, I_dis] and V in [v_min, v_max]: a root beyond the
    discharge side (I* > I_dis or V(I*) < v_min) or none gives I = min(I_dis, I_vmin), one beyond
    the charge side I = max(−I_ch, I_vmax), with V(I_vmin) = v_min, V(I_vmax) = v_max.
    Returns (I, side) with side +1 / −1 where the window is active, else 0."""

    def f(i):
        try:
            return alpha * i + voltage(cn, cp, i)[0] * (i + di) - p_req
        except OutOfRange:
            return math.nan

    def v_of(i):
        try:
            return voltage(cn, cp, i)[0]
        except OutOfRange:
            return math.nan

    def edge(side):
        if side > 0:
            if v_of(I_DIS) >= V_MIN:
                return I_DIS
            return brentq(lambda i: v_of(i) - V_MIN, 0.0, I_DIS, xtol=1e-13, rtol=4 * np.finfo(float).eps)
        if v_of(-I_CH) <= V_MAX:
            return -I_CH
        return brentq(lambda i: v_of(i) - V_MAX, -I_CH, 0.0, xtol=1e-13, rtol=4 * np.finfo(float).eps)

    a = -di
    fa = f(a)
    if fa == 0.0:
        root = a
    else:
        direction = 1.0 if fa < 0.0 else -1.0
        limit = I_DIS if direction > 0 else -I_CH
        root = None
        if (limit - a) * direction > 0.0:
            step = 0.25
            while root is None:
                b = a + direction * step
                last = (b - limit) * direction >= 0.0
                if last:
                    b = limit
                fb = f(b)
                if not math.isnan(fb) and (fb > 0.0) != (fa > 0.0):
                    lo, hi = (a, b) if a < b else (b, a)
                    root = brentq(f, lo, hi, xtol=1e-13, rtol=4 * np.finfo(float).eps, maxiter=200)
                elif last or math.isnan(fb):
                    break
                else:
                    a, fa = b, fb
                    step *= 1.25
        if root is None:  # no root inside the current window: that side's edge
            return edge(1 if direction > 0 else -1), (1 if direction > 0 else -1)
    v = v_of(root)
    if root > I_DIS or v < V_MIN:
        return edge(1), 1
    if root < -I_CH or v > V_MAX:
        return edge(-1), -1
    return root, 0


def leader_table():
    rows = [line.split(",") for line in CYCLE.read_text().splitlines()[1:] if line.strip()]
    return np.array([float(r[1]) for r in rows])


# SPEC §6: estimator matrices (nominal closed loop, u = u_req, no attack).
A_EST = np.array([[0, -1, 0], [0, 0, 1], [KP / TAU, -(KP * H + KD) / TAU, -(1 + KD * H) / TAU]])
B_EST = np.array([[1, 0, 0], [0, 0, 0], [KD / TAU, 1 / TAU, -KP / TAU]])

IV, IE, IPN, IPP, ION, IOP = 0, 3, 6, 6 + M, 6 + 2 * M, 6 + 3 * M
NSTATE = 6 + 4 * M


def algebraic(t, y, seg, attack, u_rl, alpha):
    """Everything the loop computes at (t, y): CACC, u/P, the power loop, the observer."""
    d, w, a = y[0:3]
    w_c = seg[0] + seg[1] * (t - seg[2])
    a_c = seg[1]
    da, di = attack
    e = d - H * w - DR
    e_dot = w_c - w - H * a
    u_req = KP * e + KD * e_dot + a_c + da
    u_cmd = u_req + u_rl
    p_req = KAPPA * u_cmd
    cn, cp = y[IPN:IPP], y[IPP:ION]
    current, side = solve_power(cn, cp, p_req, di, alpha)
    v, sn, sp = voltage(cn, cp, current)
    u = v * current / KAPPA
    on, op = y[ION:IOP], y[IOP:]
    v_hat = voltage(on, op, current + di)[0]
    return dict(w_c=w_c, a_c=a_c, e=e, u_req=u_req, u_cmd=u_cmd, p_req=p_req, current=current,
                voltage=v, cs_anode=sn, cs_cathode=sp, u=u, v_hat=v_hat, bms_limit=side)


def rhs(t, y, seg, attack, u_rl, alpha, hold):
    al = algebraic(t, y, seg, attack, u_rl, alpha)
    dy = np.empty(NSTATE)
    d, w, a = y[0:3]
    # SPEC §2 with the brakes: at standstill (hold) the brakes keep w from going negative,
    # ẇ = max(a, 0) while w ≤ 0; moving, ẇ = a.
    w_rate = max(a, 0.0) if (hold and w <= 0.0) else a
    dy[0] = al["w_c"] - w
    dy[1] = w_rate
    dy[2] = (al["u"] - a) / TAU
    x = y[0:3]
    xh = y[IE:IE + 3]
    uhat = np.array([al["w_c"], al["a_c"], DR])
    dy[IE:IE + 3] = A_EST @ x + B_EST @ uhat + LAMBDA * (x - xh)
    dy[IE + 1] += w_rate - a  # the estimator's speed row uses the plant's standstill mode
    i, di = al["current"], attack[1]
    dy[IPN:IPP] = NEG.rate(y[IPN:IPP], i)
    dy[IPP:ION] = POS.rate(y[IPP:ION], i)
    inj = OBS_GAIN * (al["voltage"] - al["v_hat"])
    dy[ION:IOP] = NEG.rate(y[ION:IOP], i + di) + inj * ANODE["cmax"]
    dy[IOP:] = POS.rate(y[IOP:], i + di) - inj * CATHODE["cmax"]
    return dy


SIGNALS = ["d", "w", "a", "e", "u_req", "u_rl", "u", "p_req", "current", "voltage", "cs_anode", "r_v", "r_b"]


def row(t, y, al, u_rl):
    return [t, y[0], y[1], y[2], al["e"], al["u_req"], u_rl, al["u"], al["p_req"], al["current"],
            al["voltage"], al["cs_anode"], y[2] - y[IE + 2], al["voltage"] - al["v_hat"]]


def defender(mode, y, al, attack, mem):
    """SPEC §7 at a sample: off, the model-based baseline, or the oracle; saturated."""
    if mode == "off":
        u = 0.0
    elif mode == "baseline":
        # Between samples ṙ = −λ r + δu/τ (SPEC §6), so r_k = φ r_{k−1} + (1 − φ)(δu)/(λτ) with
        # δu = D + u_{k−1}: the net disturbance D follows from two samples.
        phi = math.exp(-LAMBDA * TS)
        r = y[2] - y[IE + 2]
        d_hat = (r - phi * mem["r_prev"]) * (LAMBDA * TAU) / (1.0 - phi) - mem["u_prev"]
        u = -d_hat
    elif mode == "oracle":
        u = -(attack[0] - al["voltage"] / KAPPA * attack[1])
    else:
        raise ValueError(mode)
    mem["r_prev"] = y[2] - y[IE + 2]
    u = min(max(u, A_MIN), A_MAX)
    mem["u_prev"] = u
    return u


def simulate(case, rtol):
    tab = leader_table()
    alpha = 1.0 / KB if case["power_loop"] == "literal" else 0.0
    y = np.zeros(NSTATE)
    w0 = tab[0]
    y[0:3] = [DR + H * w0, w0, 0.0]
    y[IE:IE + 3] = y[0:3]
    for i0 in (IPN, ION):
        y[i0:i0 + M] = ANODE["c0"]
    for i0 in (IPP, IOP):
        y[i0:i0 + M] = CATHODE["c0"]
    atol = np.concatenate([np.full(6, rtol), np.full(4 * M, rtol * 1e4)])
    mem = {"r_prev": 0.0, "u_prev": 0.0}
    u_rl = 0.0
    n = int(round(STOP / TS))
    out = []
    stats = {"rhs": 0, "segments": 0}
    seg_of = lambda t: (tab[int(math.floor(t + 1e-9))], tab[int(math.floor(t + 1e-9)) + 1] - tab[int(math.floor(t + 1e-9))], math.floor(t + 1e-9))
    attack_prev = case["attack"](0.0)
    for k in range(n + 1):
        t = k * TS
        attack = case["attack"](t)
        seg = seg_of(min(t, STOP - 1.0))
        if k % OUT_EVERY == 0:
            # Left limits, as a master reads them after doStep: the previous interval's inputs
            # and action (at t = 0, the initial inputs and no action yet).
            al_prev = algebraic(t, y, seg, attack_prev, u_rl, alpha)
            out.append(row(t, y, al_prev, u_rl))
        if k == n:
            break
        # The sample sees the new inputs with the previous action.
        al = algebraic(t, y, seg, attack, u_rl, alpha)
        attack_prev = attack
        u_rl = defender(case["defender"], y, al, attack, mem)
        # The sample interval [t, t + T_s] lies inside one 1 s leader piece (T_s divides 1 s).
        # Moving, the integration stops where w reaches 0 (located by the solver's event
        # search), sets w = 0 exactly and goes on in the hold mode.
        t_a, t_b = t, (k + 1) * TS
        while t_b - t_a > 1e-12:
            hold = y[1] <= 0.0 and y[2] <= 0.0
            stop = lambda tt, yy, *args: yy[1]
            stop.terminal, stop.direction = True, -1.0
            sol = solve_ivp(rhs, (t_a, t_b), y, method="DOP853", rtol=rtol, atol=atol,
                            args=(seg, attack, u_rl, alpha, hold), events=None if hold else stop)
            if not sol.success:
                raise RuntimeError(f"t = {t_a}: {sol.message}")
            stats["rhs"] += sol.nfev
            y = sol.y[:, -1].copy()
            if sol.status == 1:  # reached w = 0 while moving
                t_a = sol.t_events[0][0]
                y = sol.y_events[0][0].copy()
                y[1] = 0.0
                stats["stops"] = stats.get("stops", 0) + 1
            else:
                t_a = t_b
        stats["segments"] += 1
    return np.array(out), stats


def ramp(t):
    return (0.0 if t < 60.0 else min(15.0, 15.0 * (t - 60.0) / 150.0), 0.0)


def sine(t):
    return (0.0, 0.0 if t < 60.0 else 20.0 * math.sin(2.0 * math.pi * 0.05 * (t - 60.0)))


CASES = {
    "nominal_us06": dict(defender="off", power_loop="ideal", attack=lambda t: (0.0, 0.0), start={},
                         what="attack-free US06, ideal power loop, no defender"),
    "case1_none": dict(defender="off", power_loop="ideal", attack=lambda t: (10.0, -2.0), start={"defender.mode": 0},
                       what="paper Case 1 (Δa = +10 m/s², ΔI = −2 A from t = 0), no defender"),
    "case1_baseline": dict(defender="baseline", power_loop="ideal", attack=lambda t: (10.0, -2.0),
                           start={"defender.mode": 1}, what="paper Case 1, model-based baseline defender"),
    "case1_oracle": dict(defender="oracle", power_loop="ideal", attack=lambda t: (10.0, -2.0),
                         start={"defender.mode": 2}, what="paper Case 1, oracle defender"),
    "ramp_delta_a": dict(defender="oracle", power_loop="ideal", attack=ramp, start={"defender.mode": 2},
                         what="Δa ramp 0 → 15 m/s² over 60…210 s, held, oracle defender"),
    "sine_delta_i": dict(defender="off", power_loop="ideal", attack=sine, start={"defender.mode": 0},
                         what="ΔI = 20 A·sin(2π·0.05 Hz·(t − 60 s)) from 60 s, no defender"),
    "literal_nominal": dict(defender="off", power_loop="literal", attack=lambda t: (0.0, 0.0),
                            start={"bms.mode": 1}, what="the paper's literal power loop (K_b = 0.1), no attack"),
}

RTOL = 1e-12
LOOSE = 1e-10


def write_readme(name, case):
    d = ROOT / name
    d.mkdir(parents=True, exist_ok=True)
    (d / "README.md").write_text(
        f"# {name}\n\n**Kind: reference** — from an independent solver, not from the FMU: "
        "`tests/reference/closed_loop.py` (the plant and residual generators written again from the spec in "
        "Python/numpy/scipy, DOP853 at rtol 1e-12, restarted at every defender sample and leader kink, the power "
        "loop solved by brentq). Versions, settings and the solver's own error: `provenance.json`.\n\n"
        f"Case: {case['what']}.\n\nThe FMU must agree within `tolerance.json`: twice its RK4 error at the default "
        "internal step 0.01 s (measured by step halving, `caev verify --loop --convergence`) plus the reference's "
        "own error. Layout as the golden cases (FMI cross-check files; communication step 0.1 s = the defender's "
        "sample time, outputs every 0.5 s). The regression golden of the same name, if any, is in `tests/golden/`. "
        f"Regenerate: `python tests/reference/closed_loop.py {name}`.\n"
    )


def write_case(name, case):
    d = ROOT / name
    write_readme(name, case)
    t0 = time.time()
    ref, stats = simulate(case, RTOL)
    wall = time.time() - t0
    loose, _ = simulate(case, LOOSE)
    header = ",".join(f'"{s}"' for s in ["time"] + SIGNALS)
    with open(d / "SecureCaev_ref.csv", "w") as f:
        f.write(header + "\n")
        for r in ref:
            f.write(",".join(repr(float(x)) for x in r) + "\n")
    with open(d / "SecureCaev_in.csv", "w") as f:
        f.write('"time","attack.delta_a","attack.delta_i"\n')
        for k in range(int(round(STOP / TS)) + 1):
            t = k * TS
            da, di = case["attack"](t)
            f.write(f"{t!r},{da!r},{di!r}\n")
    (d / "SecureCaev_ref.opt").write_text(
        f"StartTime, 0.0\nStopTime, {STOP}\nStepSize, {TS}\nRelTol, {RTOL}\nAbsTol, {RTOL}\nOutputIntervalLength, {TS * OUT_EVERY}\n"
    )
    (d / "start_values.json").write_text(json.dumps(case["start"], indent=2, sort_keys=True) + "\n")
    own = {s: float(np.max(np.abs(ref[:, k + 1] - loose[:, k + 1]))) for k, s in enumerate(SIGNALS)}
    prov = {
        "source": "independent solver: tests/reference/closed_loop.py (Python, numpy/scipy), written from SPEC §2–§7",
        "case": case["what"],
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "integrator": "scipy.integrate.solve_ivp DOP853, restarted at every defender sample (0.1 s) and leader kink (1 s)",
        "rtol": RTOL,
        "atol": {"vehicle_and_estimator": RTOL, "shells_mol_m3": RTOL * 1e4},
        "power_loop": f"{case['power_loop']}: brentq inside every right-hand side (xtol 1e-13), BMS current window "
                      f"[-{I_CH}, {I_DIS}] A and voltage window [{V_MIN}, {V_MAX}] V (defaults)",
        "brakes": "hold at standstill (default): the integration stops at w = 0 (event), then w' = max(a, 0)",
        "stops": stats.get("stops", 0),
        "shells": M,
        "inputs": "attack values at each 0.1 s communication point, held over the step (as the FMU's master applies them)",
        "outputs": "left limits at every 0.5 s (the previous interval's inputs and action), as an FMI master reads them after doStep",
        "rhs_evaluations": stats["rhs"],
        "wall_s": round(wall, 1),
        "own_error": {
            "how": f"max |run at rtol {RTOL:g} − run at rtol {LOOSE:g}| per signal (a bound on this solver's error)",
            "max_abs": own,
        },
        "command": "python tests/reference/closed_loop.py " + name,
    }
    (d / "provenance.json").write_text(json.dumps(prov, indent=2) + "\n")
    print(f"{name}: {len(ref)} samples, {stats['rhs']} rhs evaluations, {wall:.1f} s; own error "
          + ", ".join(f"{s} {own[s]:.1e}" for s in ["d", "e", "current", "voltage", "r_v", "r_b"]), flush=True)


def main():
    names = sys.argv[1:] or list(CASES)
    for n in names:
        write_case(n, CASES[n])


if __name__ == "__main__":
    main()
