"""``hoctl play``: replay results in the MeshCat viewer (a self-contained HTML file, or live)."""

from __future__ import annotations

import argparse
import sys

from hoctl.cli._common import add_command, count, finite
from hoctl.errors import HoctlError

__all__ = ["register"]


def register(sub) -> None:
    p = add_command(
        sub,
        "play",
        "Replay simulation results in 3-D: write a self-contained HTML file (MeshCat viewer, "
        "opens offline) with --html, or stream to the live MeshCat viewer with --live. Several "
        "results are shown as arms of distinct colours, the reference as a ghost arm.",
        "hoctl play out/hosmc-nna.npz out/hosmc.npz out/smc.npz out/pd.npz --html play.html\n"
        "  hoctl play out/hosmc.npz --live --port 7000",
    )
    p.add_argument("results", nargs="+", metavar="RESULT.npz", help="results of hoctl simulate")
    p.add_argument("--html", metavar="FILE", help="write the playback as one HTML file")
    p.add_argument(
        "--live",
        action="store_true",
        help="stream to the live MeshCat viewer (server on 127.0.0.1, waits for a browser)",
    )
    p.add_argument("--labels", nargs="+", metavar="LABEL", help="one legend label per result")
    p.add_argument(
        "--layout",
        choices=("side", "overlay"),
        default="side",
        help="side: arms next to each other (default); overlay: all at one place",
    )
    p.add_argument(
        "--fps",
        type=finite(1.0, 240.0),
        default=30.0,
        help="playback frames per second (default 30)",
    )
    p.add_argument("--no-ghost", action="store_true", help="do not show the reference ghost arm")
    p.add_argument(
        "--colors",
        nargs="+",
        metavar="COLOR",
        help="arm colours, one per result: #rrggbb, a name (orange, blue, ...) or 'own' "
        "(URDF colours); default: own colours for one result, a palette for several",
    )
    p.add_argument(
        "--opacity",
        type=finite(0.0, 1.0),
        default=1.0,
        help="opacity of the result arms (default 1)",
    )
    p.add_argument("--title", help="page title (HTML)")
    p.add_argument(
        "--robot",
        metavar="NAME_OR_URDF",
        help="robot of the results (default: the one each result names)",
    )
    p.add_argument(
        "--spacing", type=finite(0.0, 100.0), help="distance between arms side by side [m]"
    )
    p.add_argument(
        "--speed", type=finite(0.01, 100.0), default=1.0, help="playback speed factor (default 1)"
    )
    p.add_argument("--loop", action="store_true", help="repeat the motion")
    p.add_argument(
        "--paused", action="store_true", help="HTML: open paused at t = 0 instead of playing"
    )
    p.add_argument(
        "--no-compress",
        action="store_true",
        help="HTML: do not gzip the scene (larger file, for browsers without DecompressionStream)",
    )
    p.add_argument(
        "--port",
        type=count(1024, 65535),
        default=7000,
        help="live: port on 127.0.0.1 (default 7000)",
    )
    p.add_argument(
        "--timeout",
        type=finite(0.0, 86400.0, open_min=True),
        default=60.0,
        help="live: seconds to wait for a browser to connect (default 60)",
    )
    p.add_argument("--open", action="store_true", help="live: open the viewer in a web browser")
    p.add_argument(
        "--verbose", action="store_true", help="live: also show the MeshCat server's own messages"
    )
    p.add_argument(
        "--magnify",
        type=finite(1.0, 1e9),
        default=None,
        metavar="K",
        help="draw the arms at q_d + K (q - q_d), so that small errors show (stated on screen)",
    )
    p.add_argument(
        "--camera",
        choices=("fit", "front", "side", "top"),
        default="fit",
        help="the opening view (default fit: every arm framed); buttons switch views",
    )
    p.add_argument("--no-strip", action="store_true", help="no error strip under the view")
    p.add_argument("--no-tool-path", action="store_true", help="do not draw the tool's paths")
    p.add_argument("--gif", metavar="FILE", help="write an animated GIF (rendered in Chromium)")
    p.add_argument("--mp4", metavar="FILE", help="write an MP4 video (rendered in Chromium)")
    p.add_argument(
        "--video-fps",
        type=finite(1.0, 60.0),
        default=None,
        help="frames per second of --gif (default 10) or --mp4 (default 30)",
    )
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    if not (args.html or args.live or args.gif or args.mp4):
        raise HoctlError(
            "say where to play: --html FILE (a self-contained page), --live, --gif FILE or "
            "--mp4 FILE."
        )
    from pathlib import Path

    from hoctl.viz import meshcat

    common = {
        "labels": args.labels,
        "layout": args.layout,
        "fps": args.fps,
        "ghost_reference": not args.no_ghost,
        "colors": args.colors,
        "robot": args.robot,
        "spacing": args.spacing,
        "opacity": args.opacity,
        "magnify": args.magnify,
    }
    page = {"tool_paths": not args.no_tool_path, "strip": not args.no_strip, "camera": args.camera}
    for flag, name in ((args.gif, "gif"), (args.mp4, "mp4")):
        if flag:
            from hoctl.viz.meshcat import video

            video.check_prerequisites(name)  # all that is missing, in one line, before any work
            export = video.export_gif if name == "gif" else video.export_mp4
            fps = args.video_fps or (10.0 if name == "gif" else 30.0)
            scene = {k: v for k, v in common.items() if k != "fps"}  # the page's own rate
            out = export(args.results, Path(flag), fps=fps, title=args.title, **scene, **page)
            print(f"wrote {out} ({out.stat().st_size / 1e6:.2f} MB, {fps:g} fps)")
    if args.html:
        path = meshcat.export_html(
            args.results,
            Path(args.html),
            title=args.title,
            compress=not args.no_compress,
            loop=args.loop,
            autoplay=not args.paused,
            speed=args.speed,
            **common,
            **page,
        )
        info, _ = meshcat.read_scene(path, commands=False)
        size = path.stat().st_size
        print(
            f"wrote {path} ({size / 1e6:.2f} MB): {len(args.results)} result(s), "
            f"{info['duration']:g} s at {info['fps']:g} fps ({info['frames']} frames)"
        )
    if args.live:
        if args.verbose:
            import os

            os.environ["HOCTL_VERBOSE"] = "1"
        try:
            meshcat.play_live(
                args.results,
                port=args.port,
                timeout=args.timeout,
                speed=args.speed,
                loop=args.loop,
                open_browser=args.open,
                **common,
            )
        except KeyboardInterrupt as exc:  # the documented exit: 130 (143 for SIGTERM)
            from hoctl._signals import Interrupted

            print("hoctl play: stopped", file=sys.stderr)
            return exc.exit_code if isinstance(exc, Interrupted) else 130
    return 0
