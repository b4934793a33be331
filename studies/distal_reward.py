"""Distal reward: how reward-modulated STDP credits a pairing that dopamine follows seconds later
(issue 19, item 2; Izhikevich 2007, "Solving the distal reward problem", fig 1; DESIGN
"Learning rule": eligibility trace c with tau_c ~ 1 s, dopamine d with tau_d ~ 0.2 s).

Two measurements per recognition delay (0.2, 0.5, 1, 2 s), both in one brian2 network with
the dopamine released inside it by a VTA spike (`neurocausal.backends.spiking.distal_reward_network`):

* *clean*: one pre -> post pairing (5 ms), one release ``delay`` later; the measured weight
  change beside the closed form ``RewardModulatedSTDP.distal_dw`` (it falls as
  exp(-delay / tau_c)).
* *noisy*: 10 x 10 synapses with 1 Hz background firing in every neuron, ``trials`` trials
  each pairing pre 3 -> post 7 and rewarding ``delay`` later (Izhikevich's setting): is the
  paired synapse the one that grew (selectivity = its change over the largest chance change)?

    python studies/distal_reward.py --quick --codegen numpy --seeds 1 --out /tmp/q
"""
from __future__ import annotations

import pathlib
import sys
import time

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import _common  # noqa: E402

NAME = "distal_reward"
DELAYS = (0.2, 0.5, 1.0, 2.0)
THESIS = {"note": "not in the thesis: Izhikevich (2007) fig 1, the paired synapse grows with rewards "
                  "delayed up to 1-3 s (tau_c = 1 s)"}


def _config(quick: bool) -> dict:
    return {"delays_s": list(DELAYS), "trials": 4 if quick else 15, "background_hz": 1.0, "tau_c_s": 1.0,
            "tau_d_s": 0.2, "learning_rate": 0.5, "horizon_s": 2.0}


def run(seed: int, quick: bool = False, codegen: str = "cython", **_) -> dict:
    """Both measurements for one seed (the background trains). Returns a JSON-able dict."""
    from neurocausal.backends.spiking import distal_reward_network
    from neurocausal.plasticity import RewardModulatedSTDP

    cfg = _config(quick)
    rule = RewardModulatedSTDP(tau_c=cfg["tau_c_s"], tau_d=cfg["tau_d_s"], learning_rate=cfg["learning_rate"])
    t0 = time.perf_counter()
    rows = []
    for d in cfg["delays_s"]:
        clean = distal_reward_network(rule, [(1, 1, +1)], d, horizon=cfg["horizon_s"], codegen=codegen)
        c_pair = rule.a_plus * np.exp(-0.005 / rule.tau_plus)
        noisy = distal_reward_network(rule, [(3, 7, +1)], d, background=cfg["background_hz"], trials=cfg["trials"],
                                      horizon=cfg["horizon_s"], seed=seed, codegen=codegen)
        others = np.delete(noisy["dw"].ravel(), 3 * 10 + 7)
        rows.append({"delay_s": d, "clean_dw": float(clean["dw"][1, 1]),
                     "clean_dw_closed_form": float(rule.distal_dw(c_pair, d, 1.0, cfg["horizon_s"])),
                     "noisy_target_dw": float(noisy["dw"][3, 7]), "noisy_max_other_dw": float(others.max()),
                     "noisy_mean_other_dw": float(others.mean()),
                     "selective": bool(noisy["dw"][3, 7] > others.max())})
    return {"seed": seed, "rows": rows, "elapsed_s": round(time.perf_counter() - t0, 2)}


def warmup(codegen: str) -> None:
    """Compile the network's code once in this process (the workers copy the cache)."""
    from neurocausal.backends.spiking import distal_reward_network
    from neurocausal.plasticity import RewardModulatedSTDP

    distal_reward_network(RewardModulatedSTDP(), [(1, 1, +1)], 0.2, horizon=0.1, codegen=codegen)


def summarise(per_seed: list) -> dict:
    out = []
    for k, d in enumerate(DELAYS):
        r = [s["rows"][k] for s in per_seed]
        clean = r[0]["clean_dw"]
        out.append({"delay_s": d, "clean_dw": clean, "clean_dw_closed_form": r[0]["clean_dw_closed_form"],
                    "clean_relative_to_0.2s": clean / per_seed[0]["rows"][0]["clean_dw"],
                    "noisy_target_dw_mean": float(np.mean([x["noisy_target_dw"] for x in r])),
                    "noisy_max_other_dw_mean": float(np.mean([x["noisy_max_other_dw"] for x in r])),
                    "selective_seeds": int(sum(x["selective"] for x in r)), "seeds": len(r)})
    return {"by_delay": out}


def plot(result: dict, out) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = result["measured"]["by_delay"]
    d = [r["delay_s"] for r in rows]
    fig, ax = plt.subplots(1, 2, figsize=(9, 3.5))
    ax[0].plot(d, [r["clean_dw"] for r in rows], "o", label="brian2")
    dd = np.linspace(0, max(d), 100)
    ax[0].plot(dd, rows[0]["clean_dw_closed_form"] * np.exp(-(dd - d[0]) / result["config"]["tau_c_s"]), "-",
               label="closed form")
    ax[0].set(xlabel="pairing -> dopamine delay (s)", ylabel="weight change", title="one pairing, one release")
    ax[0].legend()
    ax[1].plot(d, [r["noisy_target_dw_mean"] for r in rows], "o-", label="paired synapse")
    ax[1].plot(d, [r["noisy_max_other_dw_mean"] for r in rows], "s--", label="largest chance change")
    ax[1].set(xlabel="delay (s)", title=f"{result['config']['trials']} trials, 1 Hz background")
    ax[1].legend()
    fig.tight_layout()
    pathlib.Path(out).mkdir(parents=True, exist_ok=True)
    fig.savefig(pathlib.Path(out) / f"{NAME}.png", dpi=120)
    plt.close(fig)


def main(argv=None) -> dict:
    ap = _common.parser(__doc__, default_seeds=4)
    args = ap.parse_args(argv)
    _common.check_args(args)
    seeds = list(range(args.seed0, args.seed0 + args.seeds))
    t0 = time.perf_counter()
    per_seed = _common.run_seeds(run, seeds, args.jobs, warmup=lambda: warmup(args.codegen), quick=args.quick,
                                 codegen=args.codegen)
    measured = summarise(per_seed)
    config = {"backend": "spiking", "codegen": args.codegen, "quick": args.quick, **_config(args.quick)}
    result = {"thesis": THESIS, "measured": measured, "config": config, "seeds": seeds, "per_seed": per_seed}
    path = _common.write_result(args.out, NAME, thesis=THESIS, measured=measured, config=config, seeds=seeds,
                                per_seed=per_seed, elapsed_s=time.perf_counter() - t0)
    plot(result, args.out)
    _common.print_table([
        (f"delay {r['delay_s']:.1f} s", "Izhikevich: learns to ~1-3 s",
         f"clean dw {r['clean_dw']:.4f} (closed form {r['clean_dw_closed_form']:.4f}, "
         f"{100 * r['clean_relative_to_0.2s']:.0f} % of 0.2 s); noisy: paired {r['noisy_target_dw_mean']:+.3f} vs "
         f"largest chance {r['noisy_max_other_dw_mean']:+.3f}, selective in {r['selective_seeds']}/{r['seeds']} seeds")
        for r in measured["by_delay"]], f"Distal reward ({len(seeds)} seeds, {args.codegen}) -> {path}")
    return result


if __name__ == "__main__":
    _common.script(main)
