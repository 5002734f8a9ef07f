"""A progress line for long simulations: nothing for a run that ends within ``delay`` seconds,
then a tqdm bar on stderr (only on a terminal) up to the last step."""

from __future__ import annotations

import sys
import time

__all__ = ["StepProgress"]


class StepProgress:
    """Call it with the step index ``k`` (cheap: it looks at the clock every 512 steps).

    Args:
        total: Number of steps.
        delay: Seconds before the bar appears [s].
        desc: The bar's label.
    """

    def __init__(self, total: int, delay: float = 2.0, desc: str = "simulating") -> None:
        self.total, self.delay, self.desc = int(total), float(delay), desc
        self._t0 = time.monotonic()
        self._bar = None
        self._done = 0

    def __call__(self, k: int) -> None:
        if k & 511:
            return
        if self._bar is None:
            if time.monotonic() - self._t0 < self.delay:
                return
            from tqdm import tqdm

            self._bar = tqdm(
                total=self.total, desc=self.desc, unit="step", file=sys.stderr, leave=False,
                disable=None, mininterval=0.5,
            )  # fmt: skip
        self._bar.update(k - self._done)
        self._done = k

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None
