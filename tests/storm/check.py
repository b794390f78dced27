#!/usr/bin/env python3
"""Asks Storm for P=? [F<=k "top_event"] in every state of chains that ccmt exported as UMB
or DRN, computes the same with scipy.sparse from PRISM's explicit files (which Storm does not
read: its explicit format wants a model hint PRISM's lacks), and compares with ccmt's own
values. Usage: check.py CASES.json

CASES.json lists {"name", "format" (umb|drn|prism), "path" (for prism: the stem), "k",
"expected": [one value per exported state]}. Exits non-zero when any value differs by more
than 1e-9, printing the largest difference per case either way.
"""
import json
import sys

import numpy
import scipy.sparse
import stormpy
import stormpy.io

TOLERANCE = 1e-9


def storm_values(case):
    path = case["path"]
    model = stormpy.build_model_from_umb(path) if case["format"] == "umb" else stormpy.build_model_from_drn(path)
    formula = stormpy.parse_properties(f'P=? [F<={case["k"]} "top_event"]')[0]
    result = stormpy.model_checking(model, formula, only_initial_states=False)
    return model.nr_states, model.nr_transitions, list(result.get_value_vector())


def prism_values(case):
    """Reads PRISM's .tra and .lab and iterates v <- [goal] + [not goal] * (P v), k times."""
    stem = case["path"]
    with open(stem + ".tra") as f:
        n, m = (int(x) for x in f.readline().split())
        rows, cols, probs = [], [], []
        for line in f:
            i, j, p = line.split()
            rows.append(int(i)); cols.append(int(j)); probs.append(float(p))
    assert len(rows) == m, f"{stem}.tra declares {m} transitions, holds {len(rows)}"
    with open(stem + ".lab") as f:
        names = {}
        for item in f.readline().split():
            index, name = item.split("=")
            names[name.strip('"')] = int(index)
        goal = numpy.zeros(n, dtype=bool)
        for line in f:
            state, labels = line.split(":")
            if names["top_event"] in (int(x) for x in labels.split()):
                goal[int(state)] = True
    matrix = scipy.sparse.csr_matrix((probs, (rows, cols)), shape=(n, n))
    values = goal.astype(float)
    for _ in range(case["k"]):
        values = numpy.where(goal, 1.0, matrix @ values)
    return n, m, list(values)


def main():
    cases = json.load(open(sys.argv[1]))
    failed = False
    for case in cases:
        tool = "scipy" if case["format"] == "prism" else "Storm"
        states, transitions, values = prism_values(case) if tool == "scipy" else storm_values(case)
        expected = case["expected"]
        if states != len(expected):
            print(f"{case['name']} ({case['format']}): {tool} has {states} states, ccmt exported {len(expected)}")
            failed = True
            continue
        worst = max((abs(a - b), i) for i, (a, b) in enumerate(zip(values, expected)))
        print(f"{case['name']} ({case['format']}, {tool}): {states} states, {transitions} transitions, "
              f"largest difference {worst[0]:.3e} (state {worst[1]})")
        if worst[0] > TOLERANCE:
            failed = True
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
