import numpy as np
from dataclasses import replace
from neurocausal.backends.spiking import SpikingMap
from neurocausal.plasticity import TEACHING_RULE
from neurocausal.population import GridCode
from neurocausal.projection import PopulationMap
for beta in (0.0, 1.54):
    rule = replace(TEACHING_RULE, pre_depression=beta)
    m = PopulationMap(GridCode((10, 10)), GridCode((20, 20)), np.full((400, 100), 0.001), name=f"fp{int(beta*100)}")
    th = m.wta.threshold
    res = {}
    spk = SpikingMap(m, seed=1, codegen="numpy", plasticity=rule)
    a, posture = m.pre.encode([0.2, -0.3]), np.array([0.5, 0.1])
    q = m.post.encode(posture)
    qt = np.clip((q / q.max() - th) / (1 - th), 0, 1)
    mr = PopulationMap(GridCode((10, 10)), GridCode((20, 20)), np.full((400, 100), 0.001), name="a")
    mt = PopulationMap(GridCode((10, 10)), GridCode((20, 20)), np.full((400, 100), 0.001), name="b")
    i = int(np.argmax(a))
    for k in range(8):
        spk.reward_window(a, q, 1.0)
        rule.reward_window(mr, a, q, 1.0, None)
        rule.reward_window(mt, a, qt, 1.0, None)
    order = np.argsort(-q)[:12]
    print("beta", beta, "theta", th)
    print(" q      ", np.round(q[order], 2))
    print(" spike  ", np.round(m.weights[order, i], 2))
    print(" twin   ", np.round(mr.weights[order, i], 2))
    print(" twin-T ", np.round(mt.weights[order, i], 2))
    for nm, W in (("spike", m.weights), ("twin", mr.weights), ("twinT", mt.weights)):
        print(f"  {nm}: sum {W.sum():.1f} n>0.05 {(W>0.05).sum()} corr-with-spike {np.corrcoef(W.ravel(), m.weights.ravel())[0,1]:.3f}")
