"""One 1-D attack sweep of the SecureCaev FMU by scripted FMPy simulation with bisection.

    python -m secure_caev.sweep --channel delta_a --defender oracle     # --fmu PATH: another FMU

prints the threshold: the largest attack magnitude for which the ego keeps d >= d_r for the
whole run. The FMU output `min_margin` is the running min(d - d_r), so a run is safe iff its
final value is >= 0 (checked as >= -1e-6 m, the same round-off allowance as `caev sweep`);
a run stops as soon as it falls below (it cannot recover).

Scenario (the same definition as `caev sweep`): leader on US06 (the FMU's default), 600 s,
communication step 0.01 s, inputs set before every fmi2DoStep(k*0.01, 0.01), and
  delta_a: a step  attack.delta_a = +magnitude from t = 0 (delta_i = 0), magnitude in [0, 16] m/s2
  delta_i: a step  attack.delta_i = -magnitude from t = 0 (delta_a = 0), magnitude in [0, 50] A
(the paper's Case-2 ranges, SPEC §8, cut to the attack input's declared range; --upper moves the
end, which must lie in that range). The defenders are the FMU's `defender.mode` codes by name.
Bisection invariant: lo is safe, hi is unsafe; stop when hi - lo <= 0.01 and report lo.
If the upper end is safe, the threshold is reported as ">= upper".
A run the FMU cannot complete (fmi2DoStep returns Discard/Error) counts as not safe: it has not
shown d >= d_r for the whole run. --margin-tol M relaxes the criterion to min_margin >= -M
(default 1e-6 m, as `caev sweep`; 0 is the bare definition).
"""

import argparse
import shutil
import sys
import tempfile
import time

from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

from secure_caev.model import Vocabulary
from secure_caev.runs import integer_codes

# The paper's two channels: channel -> (input variable, sign of the step that pushes the ego
# forward, default upper end of the search: the paper's Case-2 range).
CHANNELS = {"delta_a": ("attack.delta_a", +1.0, 16.0), "delta_i": ("attack.delta_i", -1.0, 50.0)}


def declared_upper(vocab, channel):
    """The largest magnitude the attack input's declared range allows in the channel's direction."""
    name, sign, _ = CHANNELS[channel]
    var = vocab.inputs[name]
    return var.max if sign > 0 else -var.min


def check_magnitude(vocab, channel, magnitude):
    """Refuse a search end whose step lies outside the attack input's declared range."""
    name, sign, _ = CHANNELS[channel]
    var = vocab.inputs[name]
    if not var.in_range(sign * magnitude):
        raise ValueError(f"{channel} = {sign * magnitude:g} is outside the declared range {var.range_text()} "
                         f"of the FMU input {name}")


class Sweeper:
    """One FMU instance, re-used for every run of a sweep (fmi2Reset between runs)."""

    def __init__(self, fmu, defender, stop_time=600.0, step=0.01, margin_tol=1e-6, start_values=None):
        self.md = read_model_description(fmu)
        self.vocab = Vocabulary(self.md)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.types = {v.name: v.type for v in self.md.modelVariables}
        modes = integer_codes(fmu).get("defender.mode", [])
        if defender not in modes:
            raise ValueError(f"{fmu}: defender.mode has no code {defender!r} (codes: {modes})")
        self.mode = modes.index(defender)
        self.stop_time, self.step, self.margin_tol = stop_time, step, margin_tol
        self.start_values = dict(start_values or {})
        self.unzipdir = extract(fmu, tempfile.mkdtemp(prefix="sweep_fmpy_"))
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.unzipdir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName="sweep")
        self.fmu.instantiate()
        self.fresh = True
        self.runs = 0

    def close(self):
        self.fmu.freeInstance()
        shutil.rmtree(self.unzipdir, ignore_errors=True)

    def is_safe(self, channel, magnitude):
        """Simulate one attack; True iff min(d - d_r) >= -margin_tol over the whole run."""
        name, sign, _ = CHANNELS[channel]
        attack = {"attack.delta_a": 0.0, "attack.delta_i": 0.0}
        attack[name] = sign * magnitude
        vr_in = [self.vr["attack.delta_a"], self.vr["attack.delta_i"]]
        u_in = [attack["attack.delta_a"], attack["attack.delta_i"]]
        vr_margin = [self.vr["min_margin"]]

        s = self.fmu
        if not self.fresh:
            s.reset()
        self.fresh = False
        self.runs += 1
        s.setupExperiment(startTime=0.0, stopTime=self.stop_time)
        s.setInteger([self.vr["defender.mode"]], [self.mode])
        for var, value in self.start_values.items():   # e.g. {"leader.time_offset": 30.0}
            if self.types[var] in ("Integer", "Enumeration"):
                s.setInteger([self.vr[var]], [int(value)])
            else:
                s.setReal([self.vr[var]], [float(value)])
        s.enterInitializationMode()
        s.setReal(vr_in, u_in)
        s.exitInitializationMode()

        n_steps = round(self.stop_time / self.step)
        for k in range(n_steps):
            s.setReal(vr_in, u_in)               # inputs before every doStep (a constant step here)
            try:
                s.doStep(k * self.step, self.step)   # t_k = k*h, as in FMPy and the Rust master
            except FMICallException as err:
                print(f"warning: {channel} = {magnitude:g}: the run stopped at t = {k * self.step:g} s "
                      f"({err}); counted as not safe", file=sys.stderr)
                return False
            if s.getReal(vr_margin)[0] < -self.margin_tol:
                return False                     # the running minimum can only go down
        return s.getReal(vr_margin)[0] >= -self.margin_tol


def threshold(fmu, channel, defender, lo=0.0, hi=None, tol=0.01, verbose=False, **kw):
    """Bisection for the largest safe magnitude. Returns (threshold, at_upper_end, runs).

    at_upper_end is True when the upper end itself is safe: then the threshold is ">= hi".
    The threshold is NaN when already the lower end is unsafe ("unsafe at 0", as `caev sweep`).
    """
    sw = Sweeper(fmu, defender, **kw)
    try:
        if hi is None:
            hi = min(CHANNELS[channel][2], declared_upper(sw.vocab, channel))
        check_magnitude(sw.vocab, channel, hi)
        if sw.is_safe(channel, hi):
            return hi, True, sw.runs
        if not sw.is_safe(channel, lo):
            return float("nan"), False, sw.runs
        while hi - lo > tol:                     # invariant: lo safe, hi unsafe
            mid = 0.5 * (lo + hi)
            safe = sw.is_safe(channel, mid)
            if verbose:
                print(f"  {channel} = {mid:.6f}: {'safe' if safe else 'unsafe'}", file=sys.stderr)
            lo, hi = (mid, hi) if safe else (lo, mid)
        return lo, False, sw.runs
    finally:
        sw.close()


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m secure_caev.sweep", description=__doc__.split("\n\n")[0])
    ap.add_argument("--fmu", help="the FMU (default: the one the package carries, secure_caev.paths().fmu)")
    ap.add_argument("--channel", choices=sorted(CHANNELS), default="delta_a")
    ap.add_argument("--defender", default="oracle", help="a defender.mode name of the FMU (default oracle)")
    ap.add_argument("--upper", type=float,
                    help="upper end of the search (default 16 m/s2 / 50 A, within the input's declared range)")
    ap.add_argument("--tol", type=float, default=0.01)
    ap.add_argument("--stop-time", type=float, default=600.0)
    ap.add_argument("--margin-tol", type=float, default=1e-6,
                    help="safe iff min_margin >= -MARGIN_TOL [m] (default 1e-6, as caev sweep)")
    ap.add_argument("-v", "--verbose", action="store_true", help="print every bisection run")
    a = ap.parse_args(argv)
    if a.fmu is None:
        from secure_caev.files import paths

        a.fmu = str(paths().fmu)
    t0 = time.perf_counter()
    try:
        value, at_upper, runs = threshold(a.fmu, a.channel, a.defender, hi=a.upper, tol=a.tol,
                                          verbose=a.verbose, stop_time=a.stop_time, margin_tol=a.margin_tol)
    except ValueError as err:
        ap.error(str(err))
    unit = "m/s2" if a.channel == "delta_a" else "A"
    shown = "unsafe at 0" if value != value else f">= {value:.2f}" if at_upper else f"{value:.2f}"
    print(f"defender={a.defender} channel={a.channel} threshold={shown} {unit} "
          f"({runs} runs, {time.perf_counter() - t0:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
