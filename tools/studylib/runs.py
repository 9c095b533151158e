"""The study's runs: what to run (Plan), running it (Runner) and a finished run (Run)."""
import concurrent.futures
import json
import math
import os
import subprocess
import time
from pathlib import Path

import numpy as np

OUTPUT_DT = 0.002   # every run writes here: a multiple of every step used


class RunFailed(Exception):
    pass


class Run:
    """One finished taxidyn run: its output table and summary."""

    def __init__(self, settings, csv, summary, wall, cpu):
        with open(csv) as f:
            names = f.readline().strip().split(",")
        data = np.loadtxt(csv, delimiter=",", skiprows=1, ndmin=2)
        with open(summary) as f:
            self.summary = json.load(f)
        self.settings = settings
        self.t = data[:, 0]
        self.x = {n: data[:, i] for i, n in enumerate(names) if i > 0}
        self.wall = wall
        self.cpu = cpu            # user + system CPU of the process [s]
        self.static = {n: c["static"] for n, c in self.summary["channels"].items()}
        self.min = {n: c["min"] for n, c in self.summary["channels"].items()}
        self.max = {n: c["max"] for n, c in self.summary["channels"].items()}


def label(s):
    if s["method"] == "time-history":
        txt = f"direct-{s['th']}"
    else:
        txt = f"{s['method']} {s['th']}/{s['fd']}"
    if s.get("config"):
        txt = f"{s['config']}: {txt}"
    if s.get("itol"):
        txt += f", iteration tol {s['itol']:g}"
    if s.get("causal") is False:
        txt += ", held first pass"
    txt += f", dt {s['dt']:g}"
    if s.get("fd_dt"):
        txt += f", fd_dt {s['fd_dt']:g}"
    if s.get("integ"):
        txt += f", {s['integ']}"
    if s.get("tol"):
        txt += f" tol {s['tol']:g}"
    return txt + f", {s['dur']:g} s"


def case(method, th, fd=None, dt=None, dur=10.0, fd_dt=None, integ=None, tol=None, itol=None,
         config=None, causal=None):
    """A run: integ None is the engine's default time integrator; itol the iterative
    hybrid's iteration tolerance (None: the engine's); config a key of the Runner's
    configs (None: the reference); causal False: the iterative hybrid's first pass held
    (analysis.causal_first_pass = false; None: the engine's default, causal)."""
    s = {"method": method, "th": th, "fd": fd if method in ("hybrid", "iterative") else None,
         "dt": dt, "dur": dur, "fd_dt": fd_dt, "integ": integ, "tol": tol}
    if itol is not None:
        s["itol"] = itol
    if config is not None:
        s["config"] = config
    if causal is not None:
        s["causal"] = causal
    return tuple(sorted(s.items()))


def H(th, fd=14, **kw):
    return case("hybrid", th, fd, **kw)


def D(th=14, **kw):
    return case("time-history", th, **kw)


def I(th, fd=14, **kw):
    return case("iterative", th, fd, **kw)


class Runner:
    """Runs cases through `taxidyn run`, `jobs` at a time, into a scratch directory."""

    def __init__(self, exe, tmp, jobs, configs):
        self.exe, self.tmp, self.jobs, self.configs = exe, Path(tmp), jobs, configs
        self.runs = {}
        self.count = 0

    def _run(self, key, idx):
        s = dict(key)
        csv, summ = self.tmp / f"r{idx}.csv", self.tmp / f"r{idx}.json"
        sets = {"analysis.method": s["method"], "analysis.th_modes": s["th"],
                "analysis.dt": repr(s["dt"]), "analysis.output_dt": repr(OUTPUT_DT),
                "motion.duration": repr(s["dur"])}
        if s["fd"] is not None:
            sets["analysis.fd_modes"] = s["fd"]
        if s["fd_dt"] is not None:
            sets["analysis.fd_dt"] = repr(s["fd_dt"])
        if s["integ"] is not None:
            sets["analysis.integrator"] = s["integ"]
        if s["tol"] is not None:
            sets["analysis.tolerance"] = repr(s["tol"])
        if s.get("itol") is not None:
            sets["analysis.iteration_tolerance"] = repr(s["itol"])
        if s.get("causal") is False:
            sets["analysis.causal_first_pass"] = "false"
        cmd = [str(self.exe), "run", str(self.configs[s.get("config")]), "-o", str(csv), "--summary", str(summ), "-q"]
        for k, v in sets.items():
            cmd += ["--set", f"{k}={v}"]
        log = self.tmp / f"r{idx}.log"
        t0 = time.monotonic()
        with open(log, "w") as lf:
            p = subprocess.Popen(cmd, stdout=lf, stderr=subprocess.STDOUT)
            # This child's own CPU time (user + system), whatever else runs beside it.
            _, status, ru = os.wait4(p.pid, 0)
            p.returncode = os.waitstatus_to_exitcode(status)
        wall = time.monotonic() - t0
        cpu = ru.ru_utime + ru.ru_stime
        if p.returncode != 0:
            raise RunFailed(f"{label(s)}: taxidyn exited with {p.returncode}: {log.read_text().strip()}\n"
                            f"  command: {' '.join(cmd)}")
        r = Run(s, csv, summ, wall, cpu)
        csv.unlink()
        summ.unlink()
        return key, r

    def ensure(self, keys):
        todo = [k for k in dict.fromkeys(keys) if k not in self.runs]
        with concurrent.futures.ThreadPoolExecutor(self.jobs) as ex:
            futs = []
            for k in todo:
                self.count += 1
                futs.append(ex.submit(self._run, k, self.count))
            done = dict(f.result() for f in concurrent.futures.as_completed(futs))
        # In the plan's order, whatever order they finished in (ties in the analyses then
        # resolve the same way every time).
        for k in todo:
            self.runs[k] = done[k]

    def __getitem__(self, key):
        return self.runs[key]


class Plan:
    """Every case of the study, by what it is for. fixed: the fixed-step scheme of the
    convergence in time (RK4, steps split at the kinks); the other cases use the
    engine's default integrator."""

    fixed = "rk4"

    def __init__(self, quick, facts):
        self.quick = quick
        dt_ref = facts.dt
        fx = {"integ": self.fixed}
        self.dur = 6.0 if quick else 10.0
        d = self.dur
        self.dts = ([0.0005, 0.00025, 0.000125, 0.0000625] if quick else
                    [0.002, 0.001, 0.0005, 0.00025, 0.000125, 0.0000625])
        self.fd_modes = [4, 8, 14, 26] if quick else list(range(4, 27))
        self.th_dec = [4, 8, 14, 26] if quick else [4, 6, 8, 10, 14, 26]
        # fd_dt = 8 dt where it divides output_dt; and at the default dt 2, 4, 8 dt.
        self.fddt_series = [dt for dt in self.dts if dt <= dt_ref + 1e-15]
        self.fddt_strides = [8] if quick else [2, 4, 8]
        self.fig = {th: H(th, 14, dt=dt_ref, dur=d) for th in (4, 8, 14)}
        self.fig["direct"] = D(14, dt=dt_ref, dur=d)
        # convergence in dt: the fixed-step scheme
        self.h1414 = {dt: H(14, 14, dt=dt, dur=d, **fx) for dt in self.dts}
        self.h814 = {dt: H(8, 14, dt=dt, dur=d, **fx) for dt in self.dts}
        self.d14 = {dt: D(14, dt=dt, dur=d, **fx) for dt in self.dts}
        self.fddt = {}
        for dt in self.fddt_series:
            for th in (14, 8):
                self.fddt[(th, dt, 8)] = H(th, 14, dt=dt, dur=d, fd_dt=8 * dt, **fx)
        for m in self.fddt_strides:
            for th in (14, 8):
                self.fddt[(th, dt_ref, m)] = H(th, 14, dt=dt_ref, dur=d, fd_dt=m * dt_ref, **fx)
        # the adaptive integrator: tolerance sweep at the default dt
        self.tols = [1e-6, 1e-8, 1e-10] if quick else [1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11]
        self.adapt_d = {tol: D(14, dt=dt_ref, dur=d, integ="dopri5", tol=tol) for tol in self.tols}
        self.adapt_h = {tol: H(14, 14, dt=dt_ref, dur=d, integ="dopri5", tol=tol) for tol in self.tols}
        self.modes = {p: H(8, p, dt=dt_ref, dur=d) for p in self.fd_modes}
        # The iterative hybrid 8/14: its iteration tolerance, and dt halved (against
        # direct-14 at each dt, the engine's default integrator and tolerances).
        self.itols = [1e-2, 1e-7] if quick else [1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-9]
        # From a held first pass: a causal one (the default) is within ~1e-5 of range of the
        # fixed point already, so that even 0.01 leaves only the hold.
        self.iter_tol = {tol: I(8, 14, dt=dt_ref, dur=d, itol=tol, causal=False) for tol in self.itols}
        self.iter_dt = {dt: (I(8, 14, dt=dt, dur=d), D(14, dt=dt, dur=d))  # the default tolerance
                        for dt in (dt_ref, dt_ref / 2)}
        # The 600-element beam (1202 modes), full study only: iterative 8/1202 and 8/p,
        # plain 8/1202, against direct time histories of p modes (6 s: the mat and after).
        self.b600_p = [] if quick else [26, 100, 400]
        b6 = {"dt": dt_ref, "dur": 6.0, "config": "beam600"}
        self.b600 = {}
        if not quick:
            self.b600 = {"iter": I(8, 1202, **b6), "plain": H(8, 1202, **b6)}
            for p in self.b600_p:
                self.b600[("direct", p)] = D(p, **b6)
                self.b600[("iter", p)] = I(8, p, **b6)
            # What is left between iterative 8/p and direct-p is the hold: O(dt²).
            b6h = dict(b6, dt=dt_ref / 2)
            self.b600[("direct", 100, "dt/2")] = D(100, **b6h)
            self.b600[("iter", 100, "dt/2")] = I(8, 100, **b6h)
        self.dec = {th: H(th, 26, dt=dt_ref, dur=d) for th in self.th_dec}
        flat = [H(8, 14), H(4, 14), H(14, 14), H(26, 26), D(14), D(26), D(8), D(4)]
        if quick:
            flat = flat[:2] + [D(14)]
        fdur = round(math.floor(facts.t_mat / OUTPUT_DT) * OUTPUT_DT, 6)     # 2.408 s
        self.flat = []
        for k in flat:
            s = dict(k)
            for dt in ([dt_ref, 0.002] if not quick else [dt_ref]):
                self.flat.append(case(s["method"], s["th"], s["fd"], dt=dt, dur=fdur))

    def all_cases(self):
        ks = list(self.fig.values()) + list(self.h1414.values()) + list(self.h814.values())
        ks += list(self.d14.values()) + list(self.fddt.values()) + list(self.modes.values())
        ks += list(self.dec.values()) + self.flat
        ks += list(self.adapt_d.values()) + list(self.adapt_h.values())
        ks += list(self.iter_tol.values()) + [k for pair in self.iter_dt.values() for k in pair]
        ks += [self.fig[4], self.fig[8], self.fig["direct"]]
        return ks
