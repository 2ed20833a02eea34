"""The Python module's simplify on a PLY, timed (bench/python_simplify.sh).

usage: python_simplify.py IN.ply TARGET ROUNDS"""
import sys
import time

import gravifix

path, target, rounds = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
m = gravifix.read_ply(path)
for _ in range(rounds):
    t0 = time.perf_counter()
    levels = gravifix.simplify(m["vertices"], m["faces"], [target], m["colors"], measure_error=False)
    s = time.perf_counter() - t0
    print(f"python {s:.3f} s {len(m['faces'])} faces -> {len(levels[0]['faces'])} faces")
