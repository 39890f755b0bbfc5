#!/usr/bin/env python3
"""Which quantifier procedure answers which instance: `stackstl synth --engine qe
--qe-strategy S` for S in qsat, qe, mbqi on the hand-checked problems and the paper's
case 1, one run each with a 60 s limit. Prints a Markdown table. Run from the repo root."""
import json, subprocess, time
problems = ["small/cooperative_1d", "small/antagonistic_1d", "small/chase_2d", "small/no_plan_1d",
            "tiny/reach_1d", "tiny/always_1d", "tiny/strict_infimum_1d", "tiny/two_agents_2d", "tiny/until_1d"]
cases = [(p, []) for p in problems] + [("paper/double_integrator", ["--solution", "antagonistic"])]
print("| problem | qsat | qe | mbqi |")
print("|---|---|---|---|")
for prob, extra in cases:
    cells = []
    for s in ["qsat", "qe", "mbqi"]:
        t = time.time()
        subprocess.run(["./target/release/stackstl", "synth", f"problems/{prob}.toml", "--engine", "qe",
                        "--qe-strategy", s, "--timeout", "60", "-q", "-o", "target/bench-qe.json"] + extra,
                       capture_output=True)
        dt = time.time() - t
        c = json.load(open("target/bench-qe.json"))
        b = c.get("margin_bracket") or {}
        opt = b.get("lo") if b.get("lo") is not None and b.get("lo") == b.get("hi") else None
        what = c["verdict"] + (f" {opt}" if opt is not None else "")
        cells.append(f"{what} ({dt:.2f} s)")
    print(f"| {prob}{' ' + ' '.join(extra) if extra else ''} | " + " | ".join(cells) + " |", flush=True)
