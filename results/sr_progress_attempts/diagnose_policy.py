import sys, numpy as np, gymnasium as gym, swrl_rlpd, torch
from swrl_rlpd.learners.swrl_policy import load_policy
from swrl_rlpd.eval.cases import evaluation_cases
from swrl_rlpd.policies.manual import ManualPolicy
# usage: diagnose_policy.py CHECKPOINT_OR_RUN METHOD OBJECT N  (METHOD: swrl, swrl-sk, swrl-sr or manual)
ck, method, obj, n = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
eid={"handwheel":"swrl_rlpd/HandwheelValve-v0","lever":"swrl_rlpd/LeverValve-v0"}[obj]
env=gym.make(eid)
pol = ManualPolicy(env) if method=="manual" else load_policy(method, ck, env, deterministic=True)
man=ManualPolicy(env)
torch.set_num_threads(1)
for c in evaluation_cases(obj,"paper",seed=0)[:n]:
    obs,info=env.reset(options={"case":c}); q0=info["joint_pos"]
    if hasattr(pol,"reset"): pol.reset()
    acts=[]; forces=[]; agree=0; t=0; inband=0; red=[]
    while True:
        a=pol.act(obs); acts.append(int(a["force"])); red.append(np.abs(a["redundant"]).mean())
        agree += int(a["force"])==man.act(obs)["force"]
        obs,r,te,tr,info=env.step(a); t+=1; forces.append(info["force"]); inband+=info["reward_sk"]==1
        if te or tr: break
    h=np.bincount(acts,minlength=4)/t
    print(f"ang={np.degrees(info['joint_pos']-q0):6.1f} len={t} {info['termination']:11s} inband={inband:3d} agree_manual={agree/t:.2f} acts={np.round(h,2)} F[mean,max,end]={np.mean(forces):.1f},{np.max(forces):.1f},{forces[-1]:.1f} |a_R|={np.mean(red):.2f}")
