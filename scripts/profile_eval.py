#!/usr/bin/env python3
"""Where one evaluation's time goes, counted by callgrind (instructions, not seconds, so
the figures do not drift with the machine's load; docs/notes/evaluation_cost.md, "Where
the time goes").

    python3 scripts/profile_eval.py --out DIR ROBOT.json... [--configs soft,stick,stiff]

For each robot and physics variant it runs `modevo eval ROBOT --threads 1` under
`valgrind --tool=callgrind` on a shortened protocol (1 s settle, 3 s runs: the split of a
step's cost does not depend on the run length) and prints one Markdown table: total
instructions and the share of MuJoCo's collision detection, constraint set-up, main
solver, noslip solver, the rest of mj_step, modevo's controller and everything else.

The variants: `soft` (MuJoCo's defaults, configs/paper.toml), `stick` (friction_model =
"stick": elliptic cones and noslip) and `stiff` (stick + contacts = "stiff", the
recommended physics of configs/robust.toml's nominal run).
"""

import argparse
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LINE = re.compile(r"^\s*([\d,]+) \(\s*[\d.]+%\)\s+(?:\*|>)?\s*(.*?)(?: \(\d+x\))?(?: \[.*\])?$")


def variant(name: str) -> str:
    """configs/paper.toml shortened, with the variant's physics."""
    text = (ROOT / "configs/paper.toml").read_text()
    text = text.replace("duration = 10.0", "duration = 3.0").replace(
        "settle_time = 2.0", "settle_time = 1.0"
    )
    extra = {"soft": "", "stick": 'friction_model = "stick"\n',
             "stiff": 'friction_model = "stick"\ncontacts = "stiff"\n'}[name]
    return text.replace('integrator = "Euler"\n', 'integrator = "Euler"\n' + extra)


def annotate(path: Path, tree: bool) -> list[tuple[int, str, bool]]:
    args = ["callgrind_annotate", "--inclusive=yes", "--threshold=100"]
    if tree:
        args.append("--tree=calling")
    out = subprocess.run(args + [str(path)], capture_output=True, text=True, check=True).stdout
    rows = []
    for line in out.splitlines():
        m = LINE.match(line)
        if m:
            callee = line.split(")", 1)[1].lstrip().startswith(">")
            rows.append((int(m.group(1).replace(",", "")), m.group(2).strip(), callee))
    return rows


def split(path: Path) -> dict[str, int]:
    flat = annotate(path, tree=False)
    total = next(n for n, f, _ in flat if f == "PROGRAM TOTALS")

    def incl(suffix: str) -> int:
        return max((n for n, f, _ in flat if f.endswith(suffix)), default=0)

    # The solvers are static in libmujoco (no symbol): mj_fwdConstraint's unnamed callees,
    # the main solver first, then noslip when it runs.
    tree = annotate(path, tree=True)
    solvers, inside = [], False
    for n, f, callee in tree:
        if not callee:
            inside = f.endswith(":mj_fwdConstraint")
        elif inside and "0x" in f:
            solvers.append(n)
    step = incl(":mj_step")
    parts = {
        "collision": incl(":mj_collision"),
        "constraint set-up": incl(":mj_makeConstraint") + incl(":mj_projectConstraint"),
        "main solver": solvers[0] if solvers else 0,
        "noslip": solvers[1] if len(solvers) > 1 else 0,
    }
    parts["rest of mj_step"] = step - sum(parts.values())
    parts["controller"] = incl("modevo::control::Controller::tick")
    parts["modevo, other"] = total - step - parts["controller"]
    parts["total"] = total
    return parts


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("robots", nargs="+", type=Path)
    ap.add_argument("--out", type=Path, required=True, help="folder for configs and profiles")
    ap.add_argument("--configs", default="soft,stick,stiff")
    ap.add_argument("--modevo", type=Path, default=ROOT / "target/release/modevo")
    a = ap.parse_args()
    a.out.mkdir(parents=True, exist_ok=True)
    names = a.configs.split(",")
    rows = []
    for robot in a.robots:
        for name in names:
            cfg = a.out / f"{name}.toml"
            cfg.write_text(variant(name))
            prof = a.out / f"{robot.stem}.{name}.callgrind"
            if not prof.exists():
                info = subprocess.run(
                    ["valgrind", "--tool=callgrind", f"--callgrind-out-file={prof}",
                     str(a.modevo), "eval", str(robot), "--config", str(cfg), "--threads", "1"],
                    capture_output=True, text=True)
                if info.returncode != 0:
                    print(info.stderr[-2000:], file=sys.stderr)
                    return 1
            size = subprocess.run([str(a.modevo), "eval", str(robot), "--config", str(cfg)],
                                  capture_output=True, text=True).stdout.splitlines()[0]
            rows.append((robot.stem, size.split(":")[1].split("(")[0].strip(), name, split(prof)))
    cols = ["collision", "constraint set-up", "main solver", "noslip", "rest of mj_step",
            "controller", "modevo, other"]
    print("| robot | body | physics | instructions | " + " | ".join(cols) + " |")
    print("|---" * (4 + len(cols)) + "|")
    for robot, body, name, p in rows:
        share = [f"{100 * p[c] / p['total']:.1f} %" for c in cols]
        print(f"| {robot} | {body} | {name} | {p['total'] / 1e9:.2f} G | " + " | ".join(share) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
