"""Playback page weight: file size and time to interactive in headless Chromium, for UR5 and Panda
pages of one and four results, with the meshes' light form for tinted arms (the default) and with
the mesh files embedded for them too (``light_meshes=False``), measured in the same run.

"Interactive" is from navigation to the player's first drawn frame (``hoctlPlayer.drawn``: the
scene built and two animation frames rendered), polled from the driver, fastest of ``--repeat``.
Goal: a UR5 page of four results interactive within 5 s on a 2-core machine. Needs Chromium and
chromedriver (``apt-get install chromium chromium-driver``) and selenium.
Run: ``python benchmarks/bench_playback.py [--repeat 3]``.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import hoctl
from hoctl.scenario import Scenario
from hoctl.viz.meshcat import export_html
from hoctl.viz.meshcat.video import _driver


def interactive(driver, page: Path) -> float:
    driver.get("about:blank")
    t0 = time.perf_counter()
    driver.get(page.as_uri())
    while not driver.execute_script("return !!(window.hoctlPlayer && hoctlPlayer.drawn)"):
        if driver.execute_script("return window.hoctlPlayer && hoctlPlayer.error"):
            raise RuntimeError(driver.execute_script("return hoctlPlayer.error"))
        time.sleep(0.02)
    return time.perf_counter() - t0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args(argv)
    import shutil

    driver, profile = _driver((1000, 700))
    print(f"{'page':28s} {'light meshes':>12s} {'size [MB]':>10s} {'export [s]':>10s} "
          f"{'interactive [s]':>16s}")  # fmt: skip
    try:
        with tempfile.TemporaryDirectory() as tmp:
            for name in ("ur5", "panda"):
                robot = hoctl.load_robot(name)
                run = Scenario.for_robot(robot, T=2.0).run("pd", robot)
                for n in (1, 4):
                    for light in (True, False):
                        t0 = time.perf_counter()
                        page = export_html(
                            [run] * n, Path(tmp) / f"{name}{n}{light}.html",
                            labels=[f"r{i}" for i in range(n)], light_meshes=light,
                        )  # fmt: skip
                        export = time.perf_counter() - t0
                        best = min(interactive(driver, page) for _ in range(args.repeat))
                        print(
                            f"{f'{name}, {n} result(s) + ghosts':28s} {light!s:>12s} "
                            f"{page.stat().st_size / 1e6:10.2f} {export:10.2f} {best:16.2f}"
                        )
    finally:
        driver.quit()
        shutil.rmtree(profile, ignore_errors=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
