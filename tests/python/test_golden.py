"""Golden reference traces (tests/golden/<case>/, FMI cross-check layout) replayed through FMPy.

Every case folder holding a SecureCaev_ref.csv is discovered and simulated from its
SecureCaev_in.csv with its start_values.json, exactly as the Rust master recorded it: inputs
interpolated linearly and set before every fmi2DoStep(t_k, h), t_k = k*h, h = StepSize from
SecureCaev_ref.opt (FMPy's simulate_fmu with output_interval = h does precisely this), and the
result subsampled at the reference times (every OutputIntervalLength).

Two checks per case:
  * FMPy's own cross-check rule (fmpy.util.validate_signal): a signal fails if more than 10 %
    of its samples leave the band around the reference.
  * the strict per-sample regression check |y - y_ref| <= AbsTol + RelTol*|y_ref| with the
    tolerances of SecureCaev_ref.opt.

Each case is simulated once (cached) and costs about 2 s (60 000 doSteps).
"""

from pathlib import Path

import numpy as np
import pytest
from fmpy.util import validate_signal
from fmpy.validation import validate_fmu

from conftest import golden_run as cached_run
from secure_caev.runs import golden_cases

GOLDEN = Path(__file__).resolve().parents[1] / "golden"
CASES = [p.name for p in golden_cases(GOLDEN)]


def golden_run(case, fmu_path, model_description):
    """Simulate one case once per session: (reference, result subsampled at the ref times, opt, wall s)."""
    return cached_run(fmu_path, GOLDEN / case)


def test_golden_cases_were_found():
    assert CASES, f"no golden cases under {GOLDEN}"


def test_fmpy_validate_fmu_finds_no_problems(fmu_path):
    assert validate_fmu(fmu_path) == []


@pytest.mark.parametrize("case", CASES)
def test_golden_fmpy_cross_check_band(case, fmu_path, model_description):
    ref, res, opt, wall = golden_run(case, fmu_path, model_description)
    assert len(res) == len(ref), f"{len(res)} result samples at the reference rate, {len(ref)} in the reference"
    np.testing.assert_allclose(res["time"], ref["time"], rtol=0, atol=1e-9)
    t = res["time"].copy()
    worst, failed = (0.0, None), []
    for name in ref.dtype.names[1:]:
        _, _, _, outliers = validate_signal(t=t, y=res[name], t_ref=ref["time"].copy(), y_ref=ref[name])
        share = float(np.sum(outliers)) / len(outliers)
        if share >= worst[0]:
            worst = (share, name)
        if share > 0.1:
            failed.append(f"{name}: {100 * share:.1f} % of the samples outside the band")
    assert not failed, f"{case}: " + "; ".join(failed)
    print(f"{case}: FMPy band rule ok (worst {100 * worst[0]:.2f} % outside, {worst[1]}); "
          f"simulate_fmu {wall:.2f} s wall for {round((opt['StopTime'] - opt['StartTime']) / opt['StepSize'])} doSteps")


@pytest.mark.parametrize("case", CASES)
def test_golden_strict_per_sample_tolerance(case, fmu_path, model_description):
    ref, res, opt, _ = golden_run(case, fmu_path, model_description)
    assert len(res) == len(ref)
    atol, rtol = opt.get("AbsTol", 0.0), opt["RelTol"]
    worst, failed = (0.0, None), []
    for name in ref.dtype.names[1:]:
        y, y_ref = res[name], ref[name]
        assert np.all(np.isfinite(y)), f"{case}: {name} is not finite"
        err = np.abs(y - y_ref)
        bound = atol + rtol * np.abs(y_ref)
        ratio = float(np.max(err / bound))
        if ratio >= worst[0]:
            worst = (ratio, name)
        if np.any(err > bound):
            k = int(np.argmax(err - bound))
            failed.append(f"{name}: {int(np.sum(err > bound))} samples over, first worst at t = {ref['time'][k]:g} s: "
                          f"{y[k]!r} vs {y_ref[k]!r} (|diff| {err[k]:.3g} > {bound[k]:.3g})")
    assert not failed, f"{case} (AbsTol {atol:g}, RelTol {rtol:g}): " + "; ".join(failed)
    print(f"{case}: strict check ok, max |y - y_ref| / (AbsTol + RelTol |y_ref|) = {worst[0]:.3g} ({worst[1]})")
