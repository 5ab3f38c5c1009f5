"""Prints the headline of each summary.json: computed figure beside the paper's.

Each app writes "headline": [{"quantity", "computed", "paper", "unit"}, ...]
into its summary.json (docs/output.md); this script only reads and aligns.
"""
import json
import sys


def fmt(v):
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, list):
        return "[" + ", ".join(fmt(x) for x in v) + "]"
    return str(v)


rows = []
for path in sys.argv[1:]:
    with open(path) as f:
        s = json.load(f)
    scenario = s.get("scenario", path)
    for h in s.get("headline", []):
        rows.append((scenario, h.get("quantity", ""), fmt(h.get("computed")),
                     fmt(h.get("paper")), h.get("unit", "")))
head = ("scenario", "quantity", "computed", "paper", "unit")
widths = [max(len(str(r[i])) for r in rows + [head]) for i in range(5)]
line = "  ".join("{:<%d}" % w for w in widths)
print(line.format(*head))
print(line.format(*("-" * w for w in widths)))
for r in rows:
    print(line.format(*r))
