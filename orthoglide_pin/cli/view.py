"""``orthoglide view``: show the mechanism, the gauges and the sensitivity in meshcat."""

from __future__ import annotations

import argparse
import os

from ..errors import OrthoglideError
from . import Terminated
from .common import add_closure, add_geometry, geometry_from_args

#: The posture names, for ``--help`` without importing the model (a test checks them
#: against :data:`orthoglide_pin.machine.postures.POSTURES`).
POSTURE_NAMES = ("Zero", "XMax", "XMin", "YMax", "YMin", "ZMax", "ZMin")


def add_parser(subparsers) -> None:
    """Register the ``view`` subcommand."""
    parser = subparsers.add_parser("view", help="show the mechanism, the gauges and the sensitivity in meshcat")
    add_geometry(parser)
    shown = parser.add_mutually_exclusive_group()
    shown.add_argument("--posture", default="XMax", help=f"posture to show: {', '.join(POSTURE_NAMES)} (default XMax)")
    shown.add_argument("--animate", action="store_true", help="animate the experiment's posture sequence (default: one posture)")
    parser.add_argument(
        "--param", default=None, metavar="NAME", help="parameter whose sensitivity to show, e.g. drho_x or axis_tilt_x_a (default: none)"
    )
    parser.add_argument(
        "--exaggerate",
        type=float,
        default=None,
        metavar="K",
        help="with --param: K mm or K deg added to the parameter (default 5); with --wrench/--gravity: deflections drawn K times "
        "(default 1000)",
    )
    add_closure(parser, "the mechanism drawn")
    parser.add_argument(
        "--wrench",
        metavar="FX,FY,FZ,MX,MY,MZ",
        help="wrench at the TCP, world axes [N, N m]: draw the deflected mechanism over the unloaded one (default: none)",
    )
    parser.add_argument("--gravity", action="store_true", help="load the mechanism with gravity, 9.80665 m/s^2 along -z")
    parser.add_argument(
        "--protocol",
        metavar="FILE.yaml",
        help="draw the gauges where this measurement protocol (orthoglide design) puts them (default: the paper's)",
    )
    parser.add_argument("--html", metavar="FILE", help="write a self-contained static page instead of serving (default: serve)")
    parser.add_argument("--force", action="store_true", help="overwrite an existing --html file")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    import time
    from pathlib import Path

    from .stiffness import _wrench as parse_wrench  # one parser of --wrench for the commands that take it

    geometry = geometry_from_args(args)
    wrench = parse_wrench(args.wrench)
    target = Path(args.html) if args.html else None
    from ..files import check_file_target, write_text_atomically

    if target is not None:
        # Refuse before any server starts: nothing to clean up, nothing clobbered.
        check_file_target(args.html, args.force)
        folder = target.parent if str(target.parent) else Path(".")
        if not os.access(folder, os.W_OK):
            raise OrthoglideError(f"cannot write {target}: folder {folder} is not writable")
    from ..viewer import MeshcatServer, build_scene, check_scene_arguments, static_page

    check_scene_arguments(geometry, args.posture, args.animate, args.param, args.exaggerate, args.closure, wrench, args.gravity)
    protocol = None
    if args.protocol is not None:
        from ..study.protocol import load_protocol

        if args.param is not None:
            raise OrthoglideError("--param draws the sensitivity of the paper's twelve readings: not with --protocol")
        protocol = load_protocol(args.protocol, geometry)[0]
    with MeshcatServer() as server:
        info = build_scene(
            server.vis,
            geometry,
            posture=args.posture,
            animate=args.animate,
            parameter=args.param,
            exaggerate=args.exaggerate,
            protocol=protocol,
            closure=args.closure,
            wrench=wrench,
            gravity=args.gravity,
        )
        if info.arrow_caption:
            print(info.arrow_caption)
        if target is not None:
            html = static_page(server.vis, info.arrow_caption)
            write_text_atomically(target, html, force=args.force)
            print(f"wrote {target} ({len(html) / 1e6:.1f} MB, {info.closure} closure, opens without a server)")
            return 0

        # main() turns SIGINT and SIGTERM into exceptions before the URL is announced, so
        # an early Ctrl-C also shuts the server down; here either is the normal stop.
        try:  # announced inside: a signal right after the announcement is a normal stop too
            print(f"meshcat scene at {server.url} (posture: {info.posture}, {info.closure} closure); Ctrl-C to stop", flush=True)
            while True:
                time.sleep(3600)
        except (KeyboardInterrupt, Terminated):
            print("stopping the meshcat server", flush=True)
    return 0
