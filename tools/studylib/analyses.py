"""The study's analyses: every number of the report, computed from the runs, and the
claims asserted on them (Failures). Nothing here writes text for the report."""
import math

import numpy as np

from .fmt import pct, sci
from .runs import label

from .runs import OUTPUT_DT

GEAR = ["nose.strut_force", "main.strut_force", "nose.tire_force", "main.tire_force",
        "nose.stroke", "main.stroke"]
CUTS = ["M4_aft", "V5_aft", "V9_fore"]
LOADS = [f"{c}.{r}" for c in CUTS for r in ("md", "fs")]
CHANNELS = GEAR + LOADS

# Scheme orders (README, "Method"): RK4 with steps split at the runway kinks; the
# hybrid's first-order-hold synthesis is second order.
ORDER = {"direct": 4.0, "hybrid": 2.0}
RATE_SLACK = 0.2                   # asserted: measured rate >= order - RATE_SLACK
NEAR_LIMIT = 0.05                  # hybrid-8 within 5 % of range of hybrid-14
FAR_FACTOR = 10.0                  # hybrid-4 at least 10 times farther
FLAT_LIMIT = 1e-9                  # flat-runway response / static value
GAP_SHRINK = 2.0 ** (ORDER["hybrid"] - RATE_SLACK)   # the hybrid-direct gap per dt halving

# The vehicle's facts (studylib.facts, from the config), set by use() before anything runs.
X = None
T_MAT = None      # the nose gear reaches the mat
DT_REF = None     # the config's dt


def use(facts):
    global X, T_MAT, DT_REF
    X, T_MAT, DT_REF = facts, facts.t_mat, facts.dt


# ---------------------------------------------------------------------------------------
# Comparisons


def _t0(t0):
    return T_MAT if t0 is None else t0


def window(run, t0=None):
    return run.t >= _t0(t0) - 1e-9


def drange(ref, ch, t0=None):
    m = window(ref, t0)
    return float(np.max(ref.x[ch][m]) - np.min(ref.x[ch][m]))


def diff(a, ref, ch, t0=None):
    """Peak and RMS of a - ref over t >= t0, as fractions of ref's range there."""
    if len(a.t) != len(ref.t) or np.max(np.abs(a.t - ref.t)) > 1e-9:
        raise ValueError("runs on different output grids")
    m = window(ref, t0)
    d = a.x[ch][m] - ref.x[ch][m]
    r = drange(ref, ch, t0)
    return float(np.max(np.abs(d)) / r), float(math.sqrt(np.mean(d * d)) / r)


def diff_all(a, ref, chans):
    """The largest peak difference over channels (fraction of each one's range)."""
    return max(diff(a, ref, c)[0] for c in chans)


def peak_value_diff(a, ref, ch):
    """Difference of the extremes (max and min over every step), fraction of range."""
    r = ref.max[ch] - ref.min[ch]
    return max(abs(a.max[ch] - ref.max[ch]), abs(a.min[ch] - ref.min[ch])) / r


def rate(e1, e2):
    if e1 <= 0 or e2 <= 0:
        return float("nan")
    return math.log2(e1 / e2)




# ---------------------------------------------------------------------------------------
# Analyses


class Failures:
    def __init__(self):
        self.items = []
        self.checked = []

    def check(self, ok, claim, detail, tight=0.0):
        """tight: how close to failing (1 = at the limit), to show the tightest case."""
        self.checked.append((claim, ok, detail, tight))
        if not ok:
            self.items.append(f"{claim}: {detail}")


def claims(R, P, F):
    """The source's claims: differences over t >= T_MAT for every channel."""
    h4, h8, h14, d14 = (R[P.fig[4]], R[P.fig[8]], R[P.fig[14]], R[P.fig["direct"]])
    cmp = [("hybrid 8/14 − hybrid 14/14", h8, h14),
           ("hybrid 4/14 − hybrid 14/14", h4, h14),
           ("hybrid 14/14 − direct-14", h14, d14),
           ("hybrid 8/14 − direct-14", h8, d14)]
    res = {name: {ch: diff(a, b, ch) for ch in CHANNELS} for name, a, b in cmp}
    n8, n4 = res["hybrid 8/14 − hybrid 14/14"], res["hybrid 4/14 − hybrid 14/14"]
    for ch in LOADS:
        F.check(n8[ch][0] <= NEAR_LIMIT, f"hybrid-8 within {pct(NEAR_LIMIT)} of hybrid-14 ({ch})",
                f"peak difference {pct(n8[ch][0])} of range", n8[ch][0] / NEAR_LIMIT)
        F.check(n4[ch][0] >= FAR_FACTOR * n8[ch][0],
                f"hybrid-4 at least {FAR_FACTOR:g}× farther from hybrid-14 than hybrid-8 ({ch})",
                f"hybrid-4 {pct(n4[ch][0])}, hybrid-8 {pct(n8[ch][0])}, "
                f"ratio {n4[ch][0] / max(n8[ch][0], 1e-300):.3g}",
                FAR_FACTOR * n8[ch][0] / max(n4[ch][0], 1e-300))
    return res


class Extrapolated:
    """Richardson extrapolation of two runs at dt and 2 dt, on the output grid."""

    def __init__(self, fine, coarse, order):
        k = 1.0 / (2.0 ** order - 1.0)
        self.t = fine.t
        self.x = {ch: fine.x[ch] + k * (fine.x[ch] - coarse.x[ch]) for ch in fine.x}
        self.static = fine.static


def extrapolated(fine, coarse, order):
    return Extrapolated(fine, coarse, order)


def time_convergence(R, P, F):
    dts = P.dts
    out = {"dts": dts, "direct_diff": [], "hybrid_diff": [], "gap": [], "gap8": [],
           "direct_rate": [], "hybrid_rate": [], "gap_rate": [], "per_channel": {}}
    chans = CHANNELS
    for a, b in zip(dts[:-1], dts[1:]):
        out["direct_diff"].append(diff_all(R[P.d14[a]], R[P.d14[b]], chans))
        out["hybrid_diff"].append(diff_all(R[P.h1414[a]], R[P.h1414[b]], LOADS))
    for dt in dts:
        out["gap"].append(diff_all(R[P.h1414[dt]], R[P.d14[dt]], LOADS))
        out["gap8"].append(diff_all(R[P.h814[dt]], R[P.d14[dt]], LOADS))
    for key in ("direct", "hybrid"):
        e = out[key + "_diff"]
        out[key + "_rate"] = [rate(e[i], e[i + 1]) for i in range(len(e) - 1)]
    g = out["gap"]
    out["gap_rate"] = [rate(g[i], g[i + 1]) for i in range(len(g) - 1)]
    # Per channel, the finest self-convergence rates.
    a, b, c = dts[-3:]
    for ch in CHANNELS:
        row = {}
        for key, runs, ok in (("direct", P.d14, True), ("hybrid", P.h1414, ch in LOADS)):
            if not ok:
                continue
            e1 = diff(R[runs[a]], R[runs[b]], ch)[0]
            e2 = diff(R[runs[b]], R[runs[c]], ch)[0]
            row[key] = rate(e1, e2)
        e1 = diff(R[P.h1414[b]], R[P.d14[b]], ch)[0] if ch in LOADS else 0
        e2 = diff(R[P.h1414[c]], R[P.d14[c]], ch)[0] if ch in LOADS else 0
        row["gap"] = rate(e1, e2) if ch in LOADS else float("nan")
        out["per_channel"][ch] = row
    # The hybrid's own discretization error at each dt, estimated by Richardson against
    # the next finer step (order 2): the "integration tolerance".
    out["hybrid_err_est"] = [e / (1.0 - 2.0 ** -ORDER["hybrid"]) for e in out["hybrid_diff"]]
    # The decoupled hybrid's limit: 8/14 against direct-14, both at the finest dt.
    # Assertions: the asymptotic rates (the two finest pairs) at least the order.
    for key in ("direct", "hybrid"):
        rr = out[key + "_rate"][-2:]
        F.check(min(rr) >= ORDER[key] - RATE_SLACK,
                f"{key} self-convergence rate at least its order {ORDER[key]:g} (−{RATE_SLACK})",
                "rates " + ", ".join(f"{x:.3f}" for x in out[key + "_rate"]),
                (ORDER[key] - RATE_SLACK) / max(min(rr), 1e-300))
    for i in range(len(dts) - 1):
        F.check(g[i + 1] * GAP_SHRINK <= g[i],
                "hybrid 14/14 − direct-14 gap shrinks as dt halves (by ≥ 2^%.1f)"
                % (ORDER["hybrid"] - RATE_SLACK),
                f"dt {dts[i]:g} → {dts[i + 1]:g}: gap {pct(g[i])} → {pct(g[i + 1])}",
                g[i + 1] * GAP_SHRINK / max(g[i], 1e-300))
    for i in range(len(dts) - 1):
        tol = out["hybrid_err_est"][i]
        F.check(g[i] <= 1.5 * tol,
                "hybrid 14/14 and direct-14 agree to the hybrid's integration tolerance",
                f"dt {dts[i]:g}: gap {pct(g[i])}, hybrid's estimated error {pct(tol)}",
                g[i] / max(1.5 * tol, 1e-300))
    # Reference for the error table: direct-14 at the finest dt (4th order: its error
    # is far below anything compared with it).
    return out


def fd_dt_cost(R, P, F):
    """The source's setting, synthesis coarser than the time history."""
    rows = []
    for (th, dt, m), key in sorted(P.fddt.items(), key=lambda kv: (-kv[0][0], -kv[0][1], kv[0][2])):
        same = R[P.h1414[dt]] if th == 14 else R[P.h814[dt]]
        coarse = R[key]
        # the converged answer of the same modes: direct-14 at the finest step for 14/14
        # (4th order); for 8/14 the hybrid's Richardson extrapolation from its two finest
        # steps (order 2)
        ref = R[P.d14[P.dts[-1]]] if th == 14 else extrapolated(R[P.h814[P.dts[-1]]],
                                                                 R[P.h814[P.dts[-2]]], 2.0)
        e_coarse = diff_all(coarse, same, LOADS)
        err_c = diff_all(coarse, ref, LOADS)
        err_s = diff_all(same, ref, LOADS)
        pk = max(peak_value_diff(coarse, same, ch) for ch in LOADS)
        rows.append({"th": th, "dt": dt, "m": m, "fd_dt": m * dt, "vs_same": e_coarse,
                     "err_coarse": err_c, "err_same": err_s, "peak": pk,
                     "wall": coarse.wall, "wall_same": same.wall})
    # The source's setting: dt = DT_REF, fd_dt = 8 dt.
    at_ref = [r for r in rows if r["m"] == 8 and abs(r["dt"] - DT_REF) < 1e-12]
    src = {r["th"]: r for r in at_ref}
    return {"rows": rows, "src8": src.get(8), "src14": src.get(14),
            "src_peak": max((r["peak"] for r in at_ref), default=None)}


def adaptive(R, P, F):
    """The adaptive integrator against the converged fixed-step answer."""
    dts = P.dts
    ref = extrapolated(R[P.d14[dts[-1]]], R[P.d14[dts[-2]]], ORDER["direct"])
    rk = R[P.d14[DT_REF]]
    out = {"rk4_err": diff_all(rk, ref, CHANNELS),
           "rk4_rhs": rk.summary.get("rhs_evaluations"), "rows": []}
    for tol in P.tols:
        d, h = R[P.adapt_d[tol]], R[P.adapt_h[tol]]
        out["rows"].append({"tol": tol, "direct": diff_all(d, ref, CHANNELS),
                            "hybrid": diff_all(h, ref, LOADS),
                            "rhs": d.summary.get("rhs_evaluations")})
    rows = out["rows"]
    for a, b in ((a, b) for a in rows for b in rows):
        if b["tol"] >= 1e-10 - 1e-22 and abs(a["tol"] / b["tol"] - 100) < 1e-6:
            F.check(b["direct"] * 10 <= a["direct"],
                    "dopri5 direct-14 error falls ≥ 10× per 100× tighter tolerance",
                    f"tolerance {a['tol']:g} → {b['tol']:g}: error {pct(a['direct'])} → "
                    f"{pct(b['direct'])} of range", 10 * b["direct"] / max(a["direct"], 1e-300))
    for r in rows:
        if abs(r["tol"] - 1e-8) < 1e-20:
            F.check(r["direct"] <= 1e-6, "dopri5 direct-14 at tolerance 1e-8 within 1e-6 of "
                    "range of the converged answer",
                    f"error {sci(r['direct'])} of range", r["direct"] / 1e-6)
    # For the report: how the error follows the tolerance, and the default's cost.
    out["at_1e8"] = next((r for r in rows if abs(r["tol"] - 1e-8) < 1e-20), None)
    out["follow"] = [r for r in rows if r["tol"] >= 1e-10 - 1e-22]
    out["below"] = [r for r in rows if r["tol"] < 1e-10 - 1e-22]
    out["k"] = max(r["direct"] / r["tol"] for r in out["follow"])
    return out


def mode_convergence(R, P, F):
    ref = R[P.modes[P.fd_modes[-1]]]
    res = {}
    for cut in CUTS:
        rf = f"{cut}.fs"
        for rec in ("md", "fs"):
            ch = f"{cut}.{rec}"
            hist, dyn, peak, own = [], [], [], []
            for p in P.fd_modes:
                r = R[P.modes[p]]
                m = window(ref)
                own.append(diff(r, ref, ch)[0])
                d = r.x[ch][m] - ref.x[rf][m]
                rng = drange(ref, rf)
                hist.append(float(np.max(np.abs(d)) / rng))
                dd = (r.x[ch][m] - r.static[ch]) - (ref.x[rf][m] - ref.static[rf])
                dyn.append(float(np.max(np.abs(dd)) / rng))
                rr = ref.max[rf] - ref.min[rf]
                peak.append(max(abs(r.max[ch] - ref.max[rf]), abs(r.min[ch] - ref.min[rf])) / rr)
            res[ch] = {"hist": hist, "dyn": dyn, "peak": peak, "own": own}
    return res


def needed(ps, errs, tol=0.01):
    """Smallest p from which on every tested count stays within tol."""
    best = None
    for p, e in zip(reversed(ps), reversed(errs)):
        if e <= tol:
            best = p
        else:
            break
    return best


def decoupling(R, P, F):
    ref = R[P.dec[26]]
    chans = ["nose.strut_force", "main.strut_force"] + [f"{c}.fs" for c in CUTS]
    res = {}
    for th in P.th_dec:
        r = R[P.dec[th]]
        res[th] = {ch: (peak_value_diff(r, ref, ch), diff(r, ref, ch)[0]) for ch in chans}
    return chans, res


def iterative(R, P, F):
    """The iterative hybrid against direct-14 (tolerance, dt), its cost, and the plain
    hybrid's decoupling estimate against its measured strut-force error."""
    res = {"tol": [], "dt": [], "est": [], "b600": None}
    for tol in P.itols:
        r, ref = R[P.iter_tol[tol]], R[P.fig["direct"]]
        err, worst = max((diff(r, ref, ch)[0], ch) for ch in CHANNELS)
        it = r.summary["iterations"]
        res["tol"].append({"tol": tol, "err": err, "worst": worst, "mean": it["mean"], "max": it["max"],
                           "cpu": r.cpu, "rhs": r.summary["rhs_evaluations"]})
    for dt, (ik, dk) in sorted(P.iter_dt.items(), reverse=True):
        r, d = R[ik], R[dk]
        err, worst = max((diff(r, d, ch)[0], ch) for ch in CHANNELS)
        res["dt"].append({"dt": dt, "err": err, "worst": worst, "cpu": r.cpu, "cpu_direct": d.cpu,
                          "mean": r.summary["iterations"]["mean"]})
    e0, e1 = res["dt"][0]["err"], res["dt"][1]["err"]
    res["order"] = rate(e0, e1)
    F.check(e0 < 2e-5, "iterative 8/14 within 2e-5 of range of direct-14 at dt 0.00025 (every channel)",
            f"{sci(e0)} of range ({res['dt'][0]['worst']})", e0 / 2e-5)
    F.check(res["order"] >= ORDER["hybrid"] - RATE_SLACK, "iterative 8/14 − direct-14 falls at order 2 in dt",
            f"rate {res['order']:.2f} ({sci(e0)} → {sci(e1)})",
            (ORDER["hybrid"] - RATE_SLACK) / max(res["order"], 1e-9))
    loose, tight = res["tol"][0], res["tol"][-1]
    F.check(loose["err"] > 3 * tight["err"], "iterative, held first pass: a loose iteration tolerance costs accuracy",
            f"{sci(loose['err'])} at {loose['tol']:g} against {sci(tight['err'])} at {tight['tol']:g}",
            3 * tight["err"] / loose["err"])
    # The plain hybrid's decoupling estimate against its measured strut-force error.
    d14 = R[P.fig["direct"]]
    for th in (8, 4):
        h = R[P.fig[th]]
        for g in ("nose", "main"):
            ch = f"{g}.strut_force"
            meas = float(np.max(np.abs(h.x[ch] - d14.x[ch])))
            est = h.summary["decoupling_estimate"][g]
            res["est"].append({"th": th, "gear": g, "est": est, "meas": meas, "ratio": est / meas})
            F.check(1 / 3 <= est / meas <= 3, f"decoupling estimate within a factor 3 (hybrid {th}/14, {g})",
                    f"estimate {est:.1f} {X.force_unit} against {meas:.1f} {X.force_unit} measured: ratio {est / meas:.2f}",
                    max(est / meas, meas / est) / 3)
    res["cpu"] = {"plain": R[P.fig[8]].cpu, "direct": R[P.fig["direct"]].cpu}
    return res


def beam600(R6, P, F):
    """Iterative 8/1202 on the 600-element beam against direct time histories of p modes."""
    if not P.b600:
        return None
    ref = R6[P.b600["iter"]]
    chans = [n for n in ref.x if n.endswith(".strut_force") or n.endswith(".fs")]
    rows = []

    def err(a, b):
        return max((diff(a, b, ch)[0], ch) for ch in chans)

    def row(name, r, vs, vs_name):
        e, ch = err(r, vs) if vs is not None else (None, "")
        s = r.summary
        return {"name": name, "vs": vs_name, "err": e, "worst": ch, "cpu": r.cpu,
                "steps": s.get("accepted_steps"), "rhs": s["rhs_evaluations"],
                "iters": s.get("iterations", {}).get("mean"),
                # accepted steps per pass (the iterative method counts every pass's)
                "dt_mean": s["duration"] * s.get("iterations", {}).get("mean", 1) / max(1, s.get("accepted_steps") or 1)}
    rows.append(row("iterative 8/1202", ref, None, ""))
    rows.append(row("hybrid 8/1202", R6[P.b600["plain"]], ref, "iterative 8/1202"))
    for p in P.b600_p:
        d = R6[P.b600[("direct", p)]]
        rows.append(row(f"direct-{p}", d, ref, "iterative 8/1202"))
        rows.append(row(f"iterative 8/{p}", R6[P.b600[("iter", p)]], d, f"direct-{p}"))
    half = row(f"iterative 8/100, dt {DT_REF / 2:g}", R6[P.b600[("iter", 100, "dt/2")]],
               R6[P.b600[("direct", 100, "dt/2")]], f"direct-100, dt {DT_REF / 2:g}")
    rows.append(half)
    full = next(x for x in rows if x["name"] == "iterative 8/100")
    order = rate(full["err"], half["err"])
    half["order"] = order
    F.check(order >= ORDER["hybrid"] - RATE_SLACK, "beam600: iterative 8/100 − direct-100 falls at order 2 in dt",
            f"rate {order:.2f} ({sci(full['err'])} → {sci(half['err'])})",
            (ORDER["hybrid"] - RATE_SLACK) / max(order, 1e-9))
    for p in P.b600_p:
        r = next(x for x in rows if x["name"] == f"iterative 8/{p}")
        F.check(r["err"] < 2e-4, f"beam600: iterative 8/{p} is direct-{p} to 2e-4 of range",
                f"{sci(r['err'])} of range ({r['worst']})", r["err"] / 2e-4)
    return rows


def flat_runway(R, P, F):
    """Largest dynamic response before the mat in every channel, over every run."""
    worst = {ch: (0.0, 0.0, None) for ch in CHANNELS}
    nruns = 0
    for key, r in R.runs.items():
        s = dict(key)
        nruns += 1
        for ch in CHANNELS:
            st = r.static[ch]
            if s["dur"] < T_MAT:      # every integration step, from the summary
                dev = max(abs(r.max[ch] - st), abs(r.min[ch] - st))
            else:                     # output rows before the mat
                m = r.t < T_MAT - 1e-9
                dev = float(np.max(np.abs(r.x[ch][m] - st)))
            rel = dev / abs(st)
            if rel > worst[ch][0] or worst[ch][2] is None:
                worst[ch] = (rel, dev, label(s))
    for ch in CHANNELS:
        F.check(worst[ch][0] < FLAT_LIMIT, f"flat runway: dynamic response below {FLAT_LIMIT:g} "
                f"of static ({ch})", f"{sci(worst[ch][0])} of static ({ch}), in {worst[ch][2]}",
                worst[ch][0] / FLAT_LIMIT)
    return worst, nruns


# ---------------------------------------------------------------------------------------
# Figures


def extras(R, P):
    """Numbers quoted in the discussion: the 4-mode hybrid's ringing, and how much
    response is left at the end of the run (what a one-shot periodic FFT would wrap onto
    the flat runway at its start)."""
    out = {}
    t_off = X.t_at(X.mat_end, aft=X.wheelbase)     # the main gear leaves the mat: 5.507 s
    out["t_off"] = t_off

    def dominant(run, ch, fmin=1.0):
        m = run.t > t_off
        t, x = run.t[m], run.x[ch][m]
        x = x - np.polyval(np.polyfit(t, x, 1), t)
        n = 16 * len(x)
        X = np.abs(np.fft.rfft(x * np.hanning(len(x)), n))
        f = np.fft.rfftfreq(n, OUTPUT_DT)
        k = np.argmax(np.where(f >= fmin, X, 0.0))
        return float(f[k])

    def late(run, ch, span=2.0):
        m = run.t >= run.t[-1] - span - 1e-9
        return float(np.max(run.x[ch][m]) - np.min(run.x[ch][m]))

    h4, h14 = R[P.fig[4]], R[P.fig[14]]
    ch = "V5_aft.fs"
    out["ring_f4"] = dominant(h4, ch)
    out["ring_f14"] = dominant(h14, ch)
    out["late4"], out["late14"] = late(h4, ch), late(h14, ch)
    out["late_ratio"] = out["late4"] / out["late14"]
    # apparent damping ratio of the ringing: range in two successive windows after the mat
    t0 = t_off + 0.5
    out["zeta4"] = out["zeta14"] = None
    if P.dur - t0 >= 2.0:
        tm = 0.5 * (t0 + P.dur)

        def zeta(run, f):
            def rg(a, b):
                m = (run.t >= a - 1e-9) & (run.t <= b + 1e-9)
                return float(np.max(run.x[ch][m]) - np.min(run.x[ch][m]))
            return math.log(rg(t0, tm) / rg(tm, P.dur)) / (2 * math.pi * f * (tm - t0))
        out["zeta4"] = zeta(h4, out["ring_f4"])
        out["zeta14"] = zeta(h14, out["ring_f4"])
        out["zeta_windows"] = (t0, tm, P.dur)
    h8 = R[P.fig[8]]
    m = h8.t >= h8.t[-1] - 0.5 - 1e-9
    out["residual"] = {c: float(np.max(np.abs(h8.x[c][m] - h8.static[c]))) / drange(h8, c)
                       for c in LOADS}
    # The first flexible mode's decay time constant, from the config's damping and modes.
    zeta, f1 = X.damping, X.f_flex[0]
    out["f1"], out["zeta"] = f1, zeta
    out["tau1"] = 1.0 / (zeta * 2 * math.pi * f1)
    out["f_mode3"] = X.f_flex[2]   # flexible mode 3: the first one a 4-mode time history lacks
    return out



def quoted(R, P, res):
    """Single numbers of particular runs that the report quotes."""
    h4, h8, h14, d14 = R[P.fig[4]], R[P.fig[8]], R[P.fig[14]], R[P.fig["direct"]]
    n8, n4 = res["claims"]["hybrid 8/14 − hybrid 14/14"], res["claims"]["hybrid 4/14 − hybrid 14/14"]
    ref26 = R[P.modes[P.fd_modes[-1]]]
    tc = res["time"]
    tc["gap_over_err"] = [g / e for g, e in zip(tc["gap"], tc["hybrid_err_est"])]
    return {
        # the static V9 shear: md truncated to 14 modes, fs the hand statics
        "v9_md14": h14.static["V9_fore.md"], "v9_fs14": h14.static["V9_fore.fs"],
        "static14": h14.static,
        "main_t_max": h14.summary["channels"]["main.strut_force"]["t_max"],
        "main_max": {4: h4.max["main.strut_force"], 8: h8.max["main.strut_force"],
                     14: h14.max["main.strut_force"]},
        # how much farther hybrid-4 is than hybrid-8, at least, and where
        "far": (min(n4[ch][0] / n8[ch][0] for ch in LOADS),
                min(LOADS, key=lambda ch: n4[ch][0] / n8[ch][0])),
        "wall": {dt: (R[P.d14[dt]].wall, R[P.h1414[dt]].wall) for dt in P.dts},
        "static26": ref26.static,
        "fs_range26": {cut: drange(ref26, cut + ".fs") for cut in CUTS},
        # the engine's default tolerances, as the runs' summaries report them
        "tolerance": {"hybrid": h8.summary["tolerance"], "direct": d14.summary["tolerance"]},
    }
