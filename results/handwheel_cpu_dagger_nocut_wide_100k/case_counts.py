# usage: case_counts.py A/per_case.csv B/per_case.csv [A2/per_case.csv B2/per_case.csv ...]: for each
# pair, in how many cases A turned the object further than B and less far (by more than 0.5 deg) and
# by how much on average, how many of A's and B's episodes lost the grasp, in how many of the "less"
# cases both ended at a joint limit, and A's per-case RMP minus B's (mean +- standard error over the
# cases), as `report` pairs them; with several pairs (e.g. two SwRL seeds against one baseline) also
# that RMP difference pooled over all their cases.
import csv, statistics, sys


def mean_se(values):
    return f"{statistics.mean(values):+.1f} +- {statistics.stdev(values) / len(values) ** 0.5:.1f} %"


pooled = []
for path_a, path_b in zip(sys.argv[1::2], sys.argv[2::2]):
    a, b = ({int(r["case"]): r for r in csv.DictReader(open(p))} for p in (path_a, path_b))
    diff = {c: float(a[c]["articulated"]) - float(b[c]["articulated"]) for c in a}
    further = [d for d in diff.values() if d > 0.5]
    less = [c for c, d in diff.items() if d < -0.5]
    both_limit = sum(a[c]["termination"] == b[c]["termination"] == "joint_limit" for c in less)
    lost = [sum(r["termination"] == "grasp_lost" for r in x.values()) for x in (a, b)]
    rmp = [float(a[c]["rmp"]) - float(b[c]["rmp"]) for c in a]
    pooled += rmp
    print(f"further {len(further)} (by {statistics.mean(further or [0]):.1f} on average), "
          f"less {len(less)} (by {-statistics.mean([diff[c] for c in less] or [0]):.1f}; "
          f"{both_limit} of them end at a joint limit for both), grasps lost {lost[0]} / {lost[1]}, "
          f"RMP difference {mean_se(rmp)}")
if len(sys.argv) > 3:
    print(f"pooled over {len(pooled)} cases: RMP difference {mean_se(pooled)}")
