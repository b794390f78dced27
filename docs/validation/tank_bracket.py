#!/usr/bin/env python3
"""The closed-form bracket of the holdup tank's Top Events (docs/validation.md, "A closed-form
bracket"): P(set by t - 20/3 h) <= P(event by t) <= P(set by t - d), where the dry-out set is
{P1 stuck off, P2 stuck off, V stuck on} (d = 10/3 h) and the overflow set {a pump stuck on and
V stuck off, or both pumps stuck on} (d = 5/3 h), from the independent exponential components.
Prints t, dry-out low, dry-out high, overflow low, overflow high for t = 100, 200, ..., 1000 h."""
import math

RATES = [1 / 219, 1 / 175, 1 / 320]  # total failure rates per hour of P1, P2, V


def sets(s):
    if s <= 0:
        return 0.0, 0.0
    failed = [1 - math.exp(-r * s) for r in RATES]
    on = off = [f / 2 for f in failed]  # stuck on and stuck off equally likely
    dry = off[0] * off[1] * on[2]
    any_pump_on = 1 - (1 - on[0]) * (1 - on[1])
    over = any_pump_on * off[2] + on[0] * on[1] * (1 - off[2])
    return dry, over


print("t,dry_low,dry_high,overflow_low,overflow_high")
for t in range(100, 1001, 100):
    lo = sets(t - 20 / 3)
    print(f"{t},{lo[0]:.6f},{sets(t - 10 / 3)[0]:.6f},{lo[1]:.6f},{sets(t - 5 / 3)[1]:.6f}")
