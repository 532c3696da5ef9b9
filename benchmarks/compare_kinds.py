"""Compare two kinds tables written by ``kinds_table.py --json`` row by row.

    .venv/bin/python benchmarks/compare_kinds.py tests/golden/kinds_table.json new.json [--changed CB+pyramid]

A row is "identical" when M and M-bar hash the same (bit for bit), else the verdict, iterations
and metrics of both are printed with their relative difference. Rows whose kind is listed in
``--changed`` are expected to differ (an intended change of the solver's settings for that kind);
the exit code is 1 when any other row differs or is missing.
"""
from __future__ import annotations

import argparse
import json
import sys

FIGURES = ("l_err", "planarity_max", "planarity_avg", "surface_err_max", "surface_err_avg", "colliding_pairs")


def load(path: str) -> dict:
    with open(path, encoding="utf-8") as f:
        return {(row["kind"], row["surface"], row["n"]): row for row in json.load(f)["rows"]}


def describe(row: dict) -> str:
    m = row["metrics"]
    verdict = "converged" if row["converged"] else "FAILED"
    return (f"{verdict:9s} it {row['iterations']:4d}  L-Err {m['l_err']:.3e}  Pl-Err {m['planarity_max']:.3e}  "
            f"Pr-Err {m['surface_err_max']:.3e}")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("before")
    parser.add_argument("after")
    parser.add_argument("--changed", default="", help="comma-separated kind labels expected to differ")
    args = parser.parse_args()
    before, after = load(args.before), load(args.after)
    changed = set(filter(None, args.changed.split(",")))
    unexpected = 0
    for key, old in before.items():
        label = f"{key[0]:16s} {key[1]:11s}"
        new = after.get(key)
        if new is None:
            print(f"{label} missing")
            unexpected += 1
            continue
        if new["sha256_M_Mbar"] == old["sha256_M_Mbar"]:
            print(f"{label} identical   {describe(new)}")
            continue
        expected = key[0] in changed
        unexpected += not expected
        print(f"{label} {'CHANGED' if expected else 'DIFFERS'}")
        print(f"    before {describe(old)}")
        print(f"    after  {describe(new)}")
        for name in FIGURES:
            a, b = old["metrics"][name], new["metrics"][name]
            if a != b:
                print(f"    {name:16s} {a:.6e} -> {b:.6e} (relative {abs(b - a) / max(abs(a), 1e-300):.1e})")
    identical = sum(1 for k, o in before.items() if k in after and after[k]["sha256_M_Mbar"] == o["sha256_M_Mbar"])
    print(f"\n{identical} of {len(before)} rows bit for bit identical; {unexpected} unexpected difference(s)")
    return 1 if unexpected else 0


if __name__ == "__main__":
    sys.exit(main())
