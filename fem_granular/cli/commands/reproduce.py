"""`fem-granular reproduce`: every figure and table, and results/report.md."""


ORDER = 90

def register(sub):
    p = sub.add_parser("reproduce", help="regenerate every figure and table, write report.md")
    p.add_argument("--out", default="results", help="output directory (results/)")
    p.add_argument("--only", default=None,
                   help="comma-separated scene names (e.g. fig02,table03); default all")
    p.add_argument("--quick", action="store_true",
                   help="coarse sweeps for a fast look (not the validated numbers)")
    p.add_argument("--scenes", default=None, metavar="DIR",
                   help="the scenes' folder (default: demos/ of the checkout installed, or "
                        "$FEM_GRANULAR_SCENES)")
    p.set_defaults(func=cmd_reproduce)


def cmd_reproduce(args):
    from fem_granular.studies import reproduce

    reproduce(args.out, only=args.only, quick=args.quick, scenes_dir=args.scenes)
    return 0
