"""Success rate of the VCC policy in the Gymnasium environments, random resets (docs/envs.md).

For each registered environment (``vcc_mj.envs.ENVS``) and each seed 0..N-1: ``env.reset(seed)``
(a start and a target drawn as the environment draws them), then ``VCCPolicy`` until the episode
terminates (success: every coordinate within the config's tolerance; or a MuJoCo warning) or is
truncated at the time limit. Writes success.json (the summary the page shows) into ``--out``
(default in a checkout: docs/envs/), success.csv (one row per episode) into ``--work`` (default
in a checkout: results/envs_success/, not versioned) and the measured block of the page ``--doc``
(default in a checkout: docs/envs.md), rendered from success.json; ``--page-only`` rewrites the
block from that file alone. Needs the rl extra (gymnasium).

    vcc-mj study envs_success            # 100 seeds per environment (~25 min, loaded 2 cores)
    vcc-mj study envs_success --seeds 3 --out /tmp/envs --doc /tmp/envs.md   # smoke test
    vcc-mj study envs_success --page-only
"""

from __future__ import annotations

import platform
import re
import time
from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np

from .. import __version__, envs
from ..errors import ConfigError
from ..progress import iter_bar
from ..provenance import git_commit
from .common import (
    add_page_only,
    add_work,
    argument_parser,
    docs_path,
    machine,
    page_from_summary,
    work_path,
    write_csv,
)

BEGIN, END = "<!-- BEGIN measured by vcc-mj study envs_success -->", "<!-- END measured -->"


def episode(env: gym.Env, policy: envs.VCCPolicy, seed: int) -> dict:
    obs, info = env.reset(seed=seed)
    q0, qr = obs[:3].copy(), obs[6:].copy()
    ret, steps = 0.0, 0
    while True:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        ret += float(reward)
        steps += 1
        if terminated or truncated:
            break
    why = "success" if info["is_success"] else "truncated" if truncated else "failure"
    if not info["is_success"]:  # what vcc-mj run would have said of the run
        status, reason, _ = policy.verdict(obs)
        why += f" ({status}: {reason})" if reason else f" ({status})"
    return {
        "seed": seed,
        "success": bool(info["is_success"]),
        "outcome": why,
        "time_s": float(info["time"]),
        "steps": steps,
        "return": ret,
        "theta_error": abs(float(info["theta_error"])),
        "joint_error": float(np.max(np.abs(info["joint_errors"]))),
        **{f"q0_{i}": float(v) for i, v in enumerate(q0)},
        **{f"qr_{i}": float(v) for i, v in enumerate(qr)},
    }


def measure(env_id: str, seeds: int) -> tuple[list[dict], float]:
    env = gym.make(env_id)
    policy = envs.VCCPolicy(env)
    wall = time.perf_counter()
    rows = [episode(env, policy, s) for s in iter_bar(range(seeds), env_id, unit="episode")]
    env.close()
    return rows, time.perf_counter() - wall


def summary_line(env_id: str, rows: list[dict], wall: float) -> dict:
    ok = [r for r in rows if r["success"]]
    t = np.array([r["time_s"] for r in ok]) if ok else np.array([np.nan])
    fails: dict[str, int] = {}
    for r in rows:
        if not r["success"]:
            fails[r["outcome"]] = fails.get(r["outcome"], 0) + 1
    return {
        "env": env_id,
        "episodes": len(rows),
        "successes": len(ok),
        "success_rate": len(ok) / len(rows),
        "time_to_success_median_s": float(np.median(t)),
        "time_to_success_max_s": float(np.max(t)),
        "failures": fails,
        "wall_time_s": wall,
    }


def markdown(summary: dict) -> str:
    """The measured block of the page, from the summary (success.json)."""
    seeds, commit, v = summary["seeds"], summary["commit"], summary["versions"]
    lines = [
        BEGIN,
        "",
        f"VCCPolicy from `env.reset(seed=s)`, s = 0..{seeds - 1}, each environment with its "
        "registered defaults "
        f"(vcc-mj {v['vcc_mj']} at commit {(commit or 'unknown')[:10]}, gymnasium "
        f"{v['gymnasium']}, MuJoCo {v['mujoco']}, {v['machine']}):",
        "",
        "| environment | success | time to success: median / max [s] | not successful | wall [s] |",
        "|---|---|---|---|---|",
    ]
    for s in summary["environments"]:
        fails = ", ".join(f"{k}: {v}" for k, v in sorted(s["failures"].items())) or "none"
        lines.append(
            f"| `{s['env']}` | **{s['successes']} / {s['episodes']}** "
            f"({100 * s['success_rate']:.0f} %) | {s['time_to_success_median_s']:.2f} / "
            f"{s['time_to_success_max_s']:.2f} | {fails} | {s['wall_time_s']:.0f} |"
        )
    lines += [
        "",
        "Per episode (seed, start, target, outcome, time, errors): "
        "`results/envs_success/success.csv` (not versioned); summary: `docs/envs/success.json`.",
        "",
        END,
    ]
    return "\n".join(lines)


def write_doc(doc: Path, block: str) -> None:
    if not doc.exists():
        doc.write_text(block + "\n")
        return
    text = doc.read_text()
    pattern = re.compile(re.escape(BEGIN) + ".*?" + re.escape(END), re.S)
    if not pattern.search(text):
        raise ConfigError(f"{doc}: no measured block ({BEGIN} ... {END}) to replace")
    doc.write_text(pattern.sub(lambda _: block, text))


def main(argv: list[str] | None = None) -> int:
    p = argument_parser("envs_success", __doc__)
    p.add_argument("--seeds", type=int, default=100, help="episodes per environment")
    p.add_argument(
        "--out", type=Path, default=None, help="JSON folder (default in a checkout: docs/envs)"
    )
    add_work(p, "envs_success")
    add_page_only(p)
    p.add_argument(
        "--doc",
        type=Path,
        default=None,
        help="page to update (default in a checkout: docs/envs.md)",
    )
    args = p.parse_args(argv)
    args.out = docs_path(args.out, "docs/envs", "--out")
    args.doc = docs_path(args.doc, "docs/envs.md", "--doc")
    summary_path = args.out / "success.json"
    if args.page_only:
        page_from_summary(summary_path, lambda sm: write_doc(args.doc, markdown(sm)))
        return 0
    work = work_path(args.work, "envs_success", args.out)
    commit = git_commit()  # before this script's own outputs make the tree dirty
    summaries, all_rows = [], []
    for env_id in envs.ENVS:
        rows, wall = measure(env_id, args.seeds)
        s = summary_line(env_id, rows, wall)
        print(
            f"{env_id}: {s['successes']}/{s['episodes']} in {wall:.0f} s; {s['failures']}",
            flush=True,
        )
        summaries.append(s)
        all_rows += [{"env": env_id, **r} for r in rows]
    columns = {k: [r[k] for r in all_rows] for k in all_rows[0]}
    write_csv(work / "success.csv", columns)
    summary = {
        "seeds": args.seeds,
        "commit": commit,
        "versions": {
            "vcc_mj": __version__,
            "gymnasium": gym.__version__,
            "mujoco": mujoco.__version__,
            "machine": platform.machine(),
        },
        "environments": summaries,
        "machine": machine(),
    }
    page_from_summary(summary_path, lambda sm: write_doc(args.doc, markdown(sm)), summary)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
