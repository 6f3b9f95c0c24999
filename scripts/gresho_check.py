"""Print the gresho error metric of a snapshot: python scripts/gresho_check.py SNAPSHOT"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from sph_metrics import metric  # noqa: E402

if __name__ == "__main__":
    for key, value in metric("gresho", sys.argv[1]).items():
        print(f"{key} {value:.6g}")
