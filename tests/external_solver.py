"""The source of a small external solver program, which the command-solver tests write to a file and run.

It reads each problem format with its own parser (pure Python for the text formats, numpy for the
energy ``.npz``, dimod for BQM files), an independent reading of what each format means, and
minimises or maximises that format's own objective: exhaustive search up to 12 variables, else
one-flip descents from seeded random starts until its time limit. It answers as MQLib does, or as
spins, or as JSON with a trace of new bests, and fails on request (exit status, hang, a value
short, garbage), so every way a run can fail is tested.
"""

SCRIPT = r'''
import argparse, json, random, sys, time

start = time.perf_counter()
parser = argparse.ArgumentParser()
parser.add_argument("problem")
parser.add_argument("--format", required=True)
parser.add_argument("--output", default="mqlib")
parser.add_argument("--out", default=None)
parser.add_argument("--time-limit", type=float, default=1.0)
parser.add_argument("--seed", type=int, default=0)
parser.add_argument("--zero-one", action="store_true")
parser.add_argument("--fail", default=None)
args = parser.parse_args()

if args.fail == "exit":
    print("the solver gave up", file=sys.stderr)
    sys.exit(3)
if args.fail == "hang":
    time.sleep(3600)


def text_entries(lines, base):
    return [(int(i) - base, int(j) - base, float(w)) for i, j, w in (line.split() for line in lines)]


def read(path, kind):
    """(n, M, b, c, domain, sense): value = v'Mv + b'v + c over v in {0,1} ('x') or {-1,1} ('s')."""
    if kind in ("mqlib", "orlib", "qubo"):
        lines = [l.strip() for l in open(path) if l.strip() and not l.startswith("#")]
        if kind == "qubo":
            lines = [l for l in lines if not l.startswith("c ")]
            n = int(lines[0].split()[3]); entries = text_entries(lines[1:], 0); pair = 1.0; sense = -1
        elif kind == "orlib":
            n = int(lines[1].split()[0]); count = int(lines[1].split()[1])
            entries = text_entries(lines[2:2 + count], 1); pair = 2.0; sense = 1
        else:
            n = int(lines[0].split()[0]); entries = text_entries(lines[1:], 1); pair = 2.0; sense = 1
        M = [[0.0] * n for _ in range(n)]
        b = [0.0] * n
        for i, j, w in entries:
            if i == j:
                b[i] += w
            else:  # the pair's weight in the objective, split over M[i][j] and M[j][i]
                M[i][j] += pair * w / 2; M[j][i] += pair * w / 2
        return n, M, b, 0.0, "x", sense
    if kind == "npz":
        import numpy as np
        with np.load(path) as data:
            Q = data["Q"]; h = data["h"]; c = float(data["offset"])
        return len(h), Q.tolist(), h.tolist(), c, "s", -1
    import dimod
    bqm = dimod.BinaryQuadraticModel.from_file(open(path, "rb").read())
    n = len(bqm.variables)
    M = [[0.0] * n for _ in range(n)]
    for (u, v), J in bqm.quadratic.items():
        M[u][v] += float(J) / 2; M[v][u] += float(J) / 2
    return n, M, [float(bqm.linear[i]) for i in range(n)], float(bqm.offset), "s", -1


n, M, b, c, domain, sense = read(args.problem, args.format)
low = 0 if domain == "x" else -1


def value(v):
    return sum(v[i] * sum(M[i][j] * v[j] for j in range(n)) for i in range(n)) + sum(b[i] * v[i] for i in range(n)) + c


history = []
best, best_value = None, None


def offer(v, val):
    global best, best_value
    if best is None or sense * val > sense * best_value:
        best, best_value = list(v), val
        history.append((time.perf_counter() - start, val))


if n <= 12:
    for k in range(2 ** n):
        v = [1 if (k >> i) & 1 else low for i in range(n)]
        offer(v, value(v))
else:
    rng = random.Random(args.seed)
    for restart in range(20):
        if restart and time.perf_counter() - start > args.time_limit:
            break
        v = [rng.choice((low, 1)) for _ in range(n)]
        field = [sum(M[i][j] * v[j] for j in range(n)) for i in range(n)]
        val = value(v)
        while time.perf_counter() - start < args.time_limit:
            gains = []
            for i in range(n):
                d = (1 + low - v[i]) - v[i]  # the flipped value minus the current one
                gains.append(sense * (2 * d * field[i] + M[i][i] * d * d + b[i] * d))
            i = max(range(n), key=gains.__getitem__)
            if gains[i] <= 1e-12:
                break
            d = (1 + low - v[i]) - v[i]
            val += sense * gains[i]
            v[i] += d
            for j in range(n):
                field[j] += M[j][i] * d
        offer(v, val)

spins = [1 if x == 1 else -1 for x in best]
if args.fail == "short":
    spins = spins[:-1]
if args.output == "mqlib":
    x = [1 if s == 1 else 0 for s in spins]
    text = ('%g,TEST,"%s",%r,%g,[%s]\n\nSolution:\n%s\n' % (
        args.time_limit, args.problem, best_value, time.perf_counter() - start,
        ";".join("%r:%g" % (val, t) for t, val in history), " ".join(map(str, x))))
elif args.output == "json":
    text = json.dumps({"spins": spins, "trace": [[t, val] for t, val in history]})
else:
    text = " ".join(str((s + 1) // 2) if args.zero_one else str(s) for s in spins) + "\n"
if args.fail == "garbage":
    text = "no answer here\n"
if args.out:
    open(args.out, "w").write(text)
else:
    sys.stdout.write(text)
'''
