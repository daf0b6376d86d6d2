"""`trical demo`: the whole calibration on a simulated cell (calib.app.demo)."""
from __future__ import annotations


def configure(parser) -> None:
    parser.description = ("Run TriCal end to end on a simulated cell: U-WAVE-R emulator on a pseudo-terminal, "
                          "the bridge as a separate process, the mock IRC5 running the shipped RAPID modules; "
                          "then identification, validation and a report in the work directory.")
    parser.add_argument("--seed", type=int, default=0, help="seed of the simulated robot and the plan (default 0)")
    parser.add_argument("--workdir", default="trical-demo", help="output directory (default ./trical-demo)")
    parser.add_argument("--per-ball", type=int, default=15, help="configurations per ball (default 15)")
    parser.add_argument("--repeat-cycles", type=int, default=30,
                        help="cycles per ball of the repeatability test (default 30, as ISO 9283)")
    parser.add_argument("--cell", metavar="CELL.toml", default=None,
                        help="run in this cell (its balls, first-guess base and tool, probing settings, "
                             "geometry); default: the paper's cell")
    parser.set_defaults(func=run)


def run(args) -> int:
    from calib.app.demo import DemoError, run_demo

    if not 2 <= args.repeat_cycles <= 999:
        raise DemoError(f"--repeat-cycles must be in 2..999, got {args.repeat_cycles}")
    run_demo(args.workdir, seed=args.seed, per_ball=args.per_ball, repeat_cycles=args.repeat_cycles,
             cell=args.cell)
    return 0
