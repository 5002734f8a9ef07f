"""Reproduce the paper in one call: dynamics check, Table 2, tuning, the four controllers,
figures, playback and a report (what ``hoctl reproduce`` runs).

Run: ``python examples/paper_reproduction.py [--quick] [--out hoctl-paper]``
"""

from __future__ import annotations

import argparse

from hoctl.paper import reproduce


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smaller protocols")
    parser.add_argument("--out", default="hoctl-paper", help="output folder")
    args = parser.parse_args(argv)
    report = reproduce(args.out, quick=args.quick, progress=print)
    for claim in report.claims:
        print(
            f"{'✓' if claim.reproduced else '✗'} {claim.section}: {claim.text}\n    {claim.measured}"
        )
    print(
        f"{report.n_reproduced}/{len(report.claims)} claims reproduced; see {report.files['report.html']}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
