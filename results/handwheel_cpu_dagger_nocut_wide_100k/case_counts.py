# usage: case_counts.py A/per_case.csv B/per_case.csv: in how many cases A turned the object further
# than B and less far (by more than 0.5 deg), and how many of A's and B's episodes lost the grasp.
import csv, sys

a, b = ({int(r["case"]): r for r in csv.DictReader(open(p))} for p in sys.argv[1:3])
diff = [float(a[c]["articulated"]) - float(b[c]["articulated"]) for c in a]
lost = [sum(r["termination"] == "grasp_lost" for r in x.values()) for x in (a, b)]
print(f"further {sum(d > 0.5 for d in diff)}, less {sum(d < -0.5 for d in diff)}, grasps lost {lost[0]} / {lost[1]}")
