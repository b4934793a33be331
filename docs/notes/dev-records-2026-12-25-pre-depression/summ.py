import json, sys, glob
import os
D = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "dev-records-2026-12-25-pre-gate") + "/"
sets = {"r-stdp": [D+"rstdp.log", D+"rstdp_b.log"], "gate": [D+"gate.log", D+"gate_b.log"],
        "outstar": [D+"outstar.log", D+"outstar_b.log"]}
for a in sys.argv[1:]:
    name, pat = a.split("=")
    sets[name] = sorted(glob.glob(pat))
for name, files in sets.items():
    rows = [json.loads(l) for f in files for l in open(f) if l.startswith("{")]
    rows = sorted(rows, key=lambda r: r["seed"])
    seeds = [r["seed"] for r in rows]
    out = [name, f"seeds {seeds}"]
    for reg in ("restricted", "full"):
        sb = [r[f"{reg}.{k}"] for r in rows for k in ("squash", "bend")]
        g = [r[f"{reg}.grasp"] for r in rows]
        out.append(f"{reg}: grasp {100*sum(g)/len(g):.1f} squash+bend {100*sum(sb)/len(sb):.1f}")
    cells = sum(1 for r in rows for k, v in r.items() if "." in k and v < 0.8)
    out.append(f"cells<80% {cells}/{6*len(rows)}  min {min(v for r in rows for k, v in r.items() if '.' in k):.3f}")
    print(" | ".join(out))
