"""Bit-identical results: the paper scenario's four controllers and Table 2's means, against
fingerprints recorded before the package was restructured.

On the environment they were recorded on (same NumPy, Pinocchio, Python, machine type and SIMD
level of the CPU) every metric must match to the last bit (a SHA-256 of its float64 bytes). Elsewhere the last bits may
differ (another libm or BLAS, another CPU's SIMD math): the values are compared with stated
tolerances instead — tight for tracking metrics (absolute 1e-10 for errors at round-off level),
looser for the chattering metrics of the sliding-mode laws, whose total variation amplifies
last-bit differences.
"""

from __future__ import annotations

import hashlib
import json
import platform
from importlib.metadata import version
from pathlib import Path

import numpy as np
import pytest

from hoctl import metrics
from hoctl.paper import PAPER_CONTROLLERS, paper_scenario

DATA = Path(__file__).parent / "data" / "fingerprints.json"
#: Table 2 protocol of the fingerprints (the paper's, with 5 runs).
TABLE2_RUNS = 5
#: Chattering metrics (sensitive to last-bit differences under a discontinuous law: SMC's, and
#: the super-twisting term's of the HOSMC family, 1e-3 to 1e-2 apart between an AVX2 and an
#: AVX-512 CPU).
CHATTER = ("tv_rate_late", "msd_late", "hf_ratio_late", "sign_changes_late")
#: Errors at round-off level (the HOSMC family's late error, ≈ 5e-10 rad) differ by ≈ 1e-11.
ROUND_OFF = 1e-10


def digest(value) -> str:
    a = np.ascontiguousarray(np.asarray(value, dtype=np.float64))
    return hashlib.sha256(a.tobytes()).hexdigest()[:16]


def simd() -> str:
    """The SIMD levels NumPy found on this CPU (its ``exp``, ``sin``, ``power`` ... are other
    machine code, with other last bits, on an AVX-512 CPU than on an AVX2 one)."""
    try:
        from numpy._core._multiarray_umath import __cpu_features__ as features
    except ImportError:  # pragma: no cover - another NumPy layout
        return "unknown"
    levels = (k for k, on in features.items() if on and k.startswith(("X86_V", "AVX512")))
    return ",".join(sorted(levels))


def environment() -> dict[str, str]:
    return {
        "numpy": version("numpy"),
        "pin": version("pin"),
        "python": platform.python_version(),
        "machine": platform.machine(),
        "simd": simd(),
    }


def paper_metrics() -> dict[str, dict[str, list[float]]]:
    scenario = paper_scenario()
    robot = scenario.load_robot()
    out = {}
    for name in PAPER_CONTROLLERS:
        summary = metrics.summary(scenario.run(name, robot=robot))
        out[name] = {
            k: np.atleast_1d(np.asarray(v, dtype=float)).tolist() for k, v in summary.items()
        }
    return out


def table2_means() -> dict[str, float]:
    from hoctl.paper.table2 import Table2Protocol, run_table2

    res = run_table2(Table2Protocol(runs=TABLE2_RUNS))
    return {f"{f}/{m}": res.stats(f, m).mean for f in res.protocol.functions for m in res.methods}


def record() -> dict:
    """The fingerprints of the running hoctl (``python tests/test_fingerprints.py`` rewrites the
    file; only do that for an intended change of the numbers, and say so in the commit)."""
    pm, t2 = paper_metrics(), table2_means()
    return {
        "environment": environment(),
        "paper": {
            c: {k: {"sha": digest(v), "value": v} for k, v in m.items()} for c, m in pm.items()
        },
        "table2": {k: {"sha": digest(v), "value": v} for k, v in t2.items()},
    }


#: Fingerprints recorded on other CPUs: compared with the tolerances (they never match exactly).
OTHER_CPUS = (Path(__file__).parent / "data" / "fingerprints_avx512.json",)
RECORDS = (DATA, *OTHER_CPUS)


@pytest.fixture(scope="module", params=RECORDS, ids=lambda p: p.stem)
def stored(request):
    return json.loads(request.param.read_text())


@pytest.fixture(scope="module")
def same_environment(stored):
    return stored["environment"] == environment()


@pytest.fixture(scope="session")
def now_paper():
    return paper_metrics()


@pytest.fixture(scope="session")
def now_table2():
    return table2_means()


def test_paper_scenario_metrics(stored, same_environment, now_paper):
    now = now_paper
    assert set(now) == set(stored["paper"])
    for name, table in stored["paper"].items():
        assert set(now[name]) == set(table), name
        for key, fp in table.items():
            if same_environment:
                assert digest(now[name][key]) == fp["sha"], (
                    f"{name} {key}: {now[name][key]} vs {fp['value']}"
                )
            else:
                rtol = 5e-2 if key in CHATTER else 1e-6
                np.testing.assert_allclose(
                    now[name][key], fp["value"], rtol=rtol, atol=ROUND_OFF, err_msg=f"{name} {key}"
                )


def test_table2_means(stored, same_environment, now_table2):
    now = now_table2
    assert set(now) == set(stored["table2"])
    for key, fp in stored["table2"].items():
        if same_environment:
            assert digest(now[key]) == fp["sha"], f"{key}: {now[key]!r} vs {fp['value']!r}"
        else:
            np.testing.assert_allclose(now[key], fp["value"], rtol=1e-6, err_msg=key)


def test_the_other_cpus_records_are_never_taken_for_this_one():
    for path in OTHER_CPUS:
        assert json.loads(path.read_text())["environment"] != environment()


def test_a_changed_bit_changes_the_digest():
    x = np.array([0.1, 0.2])
    y = x.copy()
    y[1] = np.nextafter(y[1], 1.0)
    assert digest(x) != digest(y) and digest(x) == digest(x.copy())


if __name__ == "__main__":  # pragma: no cover
    DATA.parent.mkdir(exist_ok=True)
    DATA.write_text(json.dumps(record(), indent=1, sort_keys=True) + "\n")
    print(f"wrote {DATA}")
