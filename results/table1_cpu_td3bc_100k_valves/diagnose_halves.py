# usage: diagnose_halves.py SWRL_RUN OBJECT N: SwRL and its two halves on N of the paper cases (every 7th), deterministic;
# per episode the articulation, termination, the share of each force action, the force and the S_R offsets at the end
import sys, numpy as np, gymnasium as gym, swrl_rlpd, torch
from swrl_rlpd.learners.swrl_policy import load_policy
from swrl_rlpd.eval.cases import evaluation_cases
torch.set_num_threads(1)
ck, obj, n = sys.argv[1], sys.argv[2], int(sys.argv[3])
eid={"handwheel":"swrl_rlpd/HandwheelValve-v0","lever":"swrl_rlpd/LeverValve-v0"}[obj]
env=gym.make(eid)
cases=evaluation_cases(obj,"paper",seed=0)
for i in range(n):
  c=cases[i*7]
  for method in ("swrl","swrl-sk","swrl-sr"):
    pol=load_policy(method, ck, env, deterministic=True)
    obs,info=env.reset(options={"case":c}); q0=info["joint_pos"]; pol.reset()
    t=0; forces=[]; acts=[]; qmax=[]
    while True:
        a=pol.act(obs); acts.append(int(a["force"]))
        obs,r,te,tr,info=env.step(a); t+=1; forces.append(info["force"])
        if te or tr: break
    off=np.round(env.unwrapped.planner.offset,2)
    h=np.bincount(acts,minlength=4)/t
    print(f"case {i*7:3d} {method:8s} ang={np.degrees(info['joint_pos']-q0):6.1f} len={t} {info['termination']:11s} acts={np.round(h,2)} F[mean,max,end]={np.mean(forces):.1f},{np.max(forces):.1f},{forces[-1]:.1f} offset_end={off}")
