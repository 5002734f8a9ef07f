"""The progress bar of long simulations: silent for short runs, then tqdm on stderr; the same
numbers with and without it."""

from __future__ import annotations

import numpy as np

from hoctl.paper import paper_scenario
from hoctl.sim.progress import StepProgress


def test_progress_appears_only_after_its_delay(monkeypatch):
    import hoctl.sim.progress as mod

    clock = [0.0]
    monkeypatch.setattr(mod.time, "monotonic", lambda: clock[0])
    bars = []

    class FakeBar:
        def __init__(self, **kw):
            self.n, self.kw = 0, kw
            bars.append(self)

        def update(self, d):
            self.n += d

        def close(self):
            self.closed = True

    import tqdm

    monkeypatch.setattr(tqdm, "tqdm", FakeBar)
    p = StepProgress(10_000, delay=2.0)
    p(0)
    p(512)
    assert not bars  # within 2 s: nothing
    clock[0] = 2.5
    p(1024)
    p(1025)  # looks at the clock every 512 steps only
    p(2048)
    assert len(bars) == 1 and bars[0].n == 2048 and bars[0].kw["total"] == 10_000
    assert bars[0].kw["disable"] is None  # tqdm's own rule: a terminal only
    p.close()
    assert bars[0].closed


def test_a_run_with_progress_gives_the_same_numbers(arm):
    sc = paper_scenario(T=1.0)
    a = sc.run("hosmc-nna", arm)
    b = sc.run("hosmc-nna", arm, progress=True)
    c = sc.run("smc", arm, compiled=False, progress=True)
    np.testing.assert_array_equal(a.q, b.q)
    assert np.isfinite(c.q).all()
