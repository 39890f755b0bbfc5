#!/usr/bin/env python3
"""Times `stackstl synth` on the paper case studies: 5 runs each, median and min-max.
Run from the repository root after `make build`. Stopgap until `stackstl bench` exists."""
import subprocess, time, json, statistics, sys
cases=[("double integrator, antagonistic","problems/paper/double_integrator.toml",["--solution","antagonistic"]),
       ("double integrator, cooperative (40 iterations)","problems/paper/double_integrator.toml",["--solution","cooperative","--max-iters","40"]),
       ("double integrator, auto (10 iterations per kind)","problems/paper/double_integrator.toml",["--max-iters","10"]),
       ("multi-agent, cooperative","problems/paper/multi_agent.toml",["--solution","cooperative"])]
rows=[]
for name,prob,args in cases:
    ts=[];cert=None
    for i in range(5):
        t=time.time()
        subprocess.run(["./target/release/stackstl","synth",prob,"-q","-o","target/bench-cert.json"]+args,capture_output=True)
        ts.append(time.time()-t)
        cert=json.load(open("target/bench-cert.json"))
    w=cert["worst_case"]
    rows.append((name, statistics.median(ts), min(ts), max(ts), cert["verdict"], cert["stats"]["iterations"], w["leader_robustness"], w["cost"], cert.get("optimal")))
    print(rows[-1], flush=True)
json.dump(rows, open("target/bench-rows.json","w"))
