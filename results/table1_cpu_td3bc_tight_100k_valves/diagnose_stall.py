"""In the stalled handwheel cases of the cpu-td3bc-tight checkpoint: how many steps sit at 0 N,
and what the S_K policy chooses there against the Manual rule."""
import json, csv, numpy as np, gymnasium as gym, torch
import swrl_rlpd.envs.registration  # noqa
from swrl_rlpd.eval.evaluate import PolicySpec, make_policy, policy_env_kwargs
from swrl_rlpd.policies.manual import ManualPolicy
torch.set_num_threads(1)
RUN='results/table1_cpu_td3bc_tight_100k_valves/handwheel/handwheel/swrl'; E=RUN+'/eval/handwheel'
cases=json.load(open(f'{E}/swrl/cases.json'))['cases']
sw=list(csv.DictReader(open(f'{E}/swrl/per_case.csv'))); man=list(csv.DictReader(open(f'{E}/manual/per_case.csv')))
stalled=[i for i in range(120) if sw[i]['termination']=='time_limit' and float(sw[i]['articulated'])<0.5*float(man[i]['articulated'])]
spec=PolicySpec('swrl','swrl_rlpd/HandwheelValve-v0',RUN)
env=gym.make(spec.env_id, **policy_env_kwargs(spec,{})); pol=make_policy(spec,env); rule=ManualPolicy(env)
steps=zero=0; choice=np.zeros(4,int); rule_up=0; agree=0
for i in stalled:
    obs,info=env.reset(seed=i,options={'case':cases[i]}); done=False
    while not done:
        a=pol.act(obs); m=rule.force_index(obs[-1]); steps+=1; agree+=int(a['force']==m)
        if env.unwrapped.force==0.0:
            zero+=1; choice[a['force']]+=1; rule_up+=int(m==rule.choices['up'])
        obs,_,te,tr,info=env.step(a); done=te or tr
print(f'stalled cases {len(stalled)}, steps {steps}, at 0 N {zero} ({zero/steps:.0%}); S_K choice there (up, hold, down, cut) {choice.tolist()}; Manual rule says up in {rule_up}; S_K agrees with the rule on {agree/steps:.0%} of all steps')
