#!/usr/bin/env python3
"""Time from Ctrl-C (SIGINT) or SIGTERM to the exit of a running `ccmt run`.

Builds a map that would take minutes (a drift scenario of 2e6 cells x 3 configurations x 256
points, full extent), interrupts it 0.5 to 1.1 s after it starts, and prints the median and
the largest delay over 7 runs per signal. Usage: scripts/interrupt-latency.py [PATH-TO-CCMT]
"""
import pathlib
import signal
import statistics
import subprocess
import sys
import tempfile
import time

root = pathlib.Path(__file__).resolve().parent.parent
ccmt = sys.argv[1] if len(sys.argv) > 1 else str(root / "target/release/ccmt")
text = (root / "scenarios/drift-analytic.toml").read_text()
text = (
    text.replace("cells = 10", "cells = 2000000")
    .replace("points = { x = 4 }", "random = 256\nseed = 3")
    .replace("[initial]", '[map]\nextent = "full"\n\n[initial]')
)
with tempfile.TemporaryDirectory() as d:
    scenario = pathlib.Path(d) / "slow.toml"
    scenario.write_text(text)
    out = pathlib.Path(d) / "out.json"
    for sig in (signal.SIGINT, signal.SIGTERM):
        delays = []
        for i in range(7):
            p = subprocess.Popen(
                [ccmt, "run", str(scenario), "--format", "json", "-o", str(out)],
                stderr=subprocess.DEVNULL,
            )
            time.sleep(0.5 + 0.1 * i)
            t = time.monotonic()
            p.send_signal(sig)
            status = p.wait()
            delays.append((time.monotonic() - t) * 1000)
            assert status == 130, f"exit status {status}"
            assert not out.exists(), "an interrupted run left an output file"
        print(f"{sig.name}: median {statistics.median(delays):.0f} ms, max {max(delays):.0f} ms")
