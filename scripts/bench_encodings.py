#!/usr/bin/env python3
"""Times `stackstl check --encoding affine|state-vars` on the shipped paper plans:
10 runs each, alternating, median wall time and the ratio. Run from the repository root."""
import subprocess, time, statistics
cases = [("double_integrator", p) for p in ("antagonistic", "cooperative", "refuted")] + [("multi_agent", "multi_agent_cooperative")]
for prob, plan in cases:
    times = {"affine": [], "state-vars": []}
    for _ in range(10):
        for enc in times:
            t = time.time()
            subprocess.run(["./target/release/stackstl", "check", f"problems/paper/{prob}.toml", f"problems/paper/plans/{plan}.json", "--encoding", enc], capture_output=True)
            times[enc].append(time.time() - t)
    a, s = statistics.median(times["affine"]), statistics.median(times["state-vars"])
    print(f"| {prob} / {plan} | {a*1000:.0f} ms | {s*1000:.0f} ms | {s/a:.2f} |")
