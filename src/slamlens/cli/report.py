"""``slamlens report RUN [RUN ...] --out report.html``: one self-contained HTML page of run folders (see
:mod:`slamlens.eval.report_html`)."""


def register(subparsers):
    p = subparsers.add_parser("report", help="write a self-contained HTML page of run folders (plots embedded)")
    p.add_argument("runs", nargs="+", help="run folders (slamlens run --out)")
    p.add_argument("--out", required=True, help="HTML file to write")
    p.add_argument("--title", default="slamlens report")
    p.set_defaults(func=run)


def run(args):
    from slamlens.eval.report_html import write_report

    figures = write_report(args.runs, args.out, args.title)
    print(f"wrote {args.out} ({len(args.runs)} runs; figures: {', '.join(figures)})")
    return 0
