"""Global reorientation maps (docs/global.md): any start to six body-angle targets.

For each robot, a grid of starts -- the space robot's (psi1, psi2) cell centres of [-pi, pi)^2,
the hopping robot's (l0, psi0) on [0.2, 1.2] m x [-2.5, 2.5] rad, theta(0) the config's -- and
each target theta_r = theta(0) + delta, delta in {-pi, -pi/2, -pi/4, pi/4, pi/2, pi} (the joint
targets the config's), one batch per delta with ``stop_when_converged = (1e-4, 1e-4)``: whether
the run converged (every joint and theta within 1e-4, wrapped), when, its peak joint speed and
its joint travel. Schedules: ``global`` (configs/<robot>_global.yaml), ``paper``
(configs/<robot>.yaml) and ``converged`` (configs/<robot>_converged.yaml). An n x n grid is the
60 x 60 grid or an evenly spaced subgrid of it (n divides 60).

One CSV per (robot, schedule, model, n, delta) in the work folder ``--work`` (default in a
checkout: results/global/, not versioned; an interrupted study keeps the finished ones and skips
them when run again); ``--doc`` reads them all, draws the figures into ``--out`` (default in a
checkout: docs/global/), writes there the page's summary (summary.json: every number the page
shows) and renders the page ``--page`` (default in a checkout: docs/global.md) from it;
``--page-only`` renders the page from that summary alone, running nothing.

``--mismatch`` runs both global configs on plants whose parameters are each off by +-5 % (random
signs, seeded draws) on the reduced model and in MuJoCo (mismatch.csv in the work folder);
``--whole-turns`` the ``target.whole_turns`` examples (whole_turns.json there); ``--hop``
the hop's trade-off curve, its MuJoCo run (there) and its figure and a frame of its video
(in ``--out``).

Usage::

    vcc-mj study global --robot space --schedule global --model reduced --n 60
    vcc-mj study global --robot space --schedule global --model mujoco --n 10
    vcc-mj study global --mismatch --draws 5
    vcc-mj study global --whole-turns
    vcc-mj study global --doc
    vcc-mj study global --page-only
"""

from __future__ import annotations

from pathlib import Path

from ..common import (
    add_page_only,
    add_work,
    argument_parser,
    docs_path,
    page_from_summary,
    work_path,
)
from .hop import hop_tradeoff
from .maps import FULL, run_batch
from .mismatch import mismatch_study
from .page import SUMMARY, render, write_doc
from .whole_turns import whole_turns_study

#: the default --out (figures, the page's summary) and --page, inside a checkout
OUT = "docs/global"
DOC = "docs/global.md"


def main(argv: list[str] | None = None) -> int:
    p = argument_parser("global", __doc__)
    p.add_argument("--robot", choices=["space", "hopping"])
    p.add_argument("--schedule", choices=["global", "paper", "converged"], default="global")
    p.add_argument("--model", choices=["reduced", "mujoco"], default="reduced")
    p.add_argument("--n", type=int, default=FULL)
    p.add_argument("--nthread", type=int, default=1)
    p.add_argument("--hop", action="store_true", help="the hop: trade-off curve and MuJoCo run")
    p.add_argument("--doc", action="store_true", help="figures, summary and page from the CSVs")
    add_page_only(p)
    p.add_argument("--mismatch", action="store_true", help="the global configs on +-5 %% plants")
    p.add_argument("--draws", type=int, default=5, help="plants per robot of --mismatch")
    p.add_argument("--whole-turns", action="store_true", help="the target.whole_turns examples")
    p.add_argument(
        "--out",
        type=Path,
        default=None,
        help=f"folder of the figures and the page's summary (default in a checkout: {OUT})",
    )
    add_work(p, "global")
    p.add_argument(
        "--page",
        type=Path,
        default=None,
        help=f"the page --doc writes (default in a checkout: {DOC})",
    )
    args = p.parse_args(argv)
    runs = args.hop or args.mismatch or args.whole_turns
    if args.robot is None and not (args.doc or args.page_only or runs):
        p.error("--robot is required unless --doc, --page-only, --hop, --mismatch or --whole-turns")
    if args.n < 1 or FULL % args.n:
        p.error(f"--n {args.n}: must divide {FULL}")
    out = docs_path(args.out, OUT, "--out")
    if args.page_only:
        page = docs_path(args.page, DOC, "--page")
        page_from_summary(out / SUMMARY, lambda sm: render(sm, out, page))
        return 0
    work = work_path(args.work, "global", args.out)
    if args.doc:
        write_doc(work, out, docs_path(args.page, DOC, "--page"))
        return 0
    work.mkdir(parents=True, exist_ok=True)
    if args.mismatch:
        mismatch_study(work, args.draws)
        return 0
    if args.whole_turns:
        whole_turns_study(work)
        return 0
    if args.hop:
        hop_tradeoff(work, out)
        return 0
    run_batch(work, args.robot, args.schedule, args.model, args.n, args.nthread)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
