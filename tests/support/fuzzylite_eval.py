#!/usr/bin/env python3
"""Evaluates an exported SFC in other fuzzy-logic tools, for tests/export.rs.

usage: fuzzylite_eval.py MODE FILE < points > outputs

Reads lines "x1 x2" (deg, deg/s) from standard input and prints one output per line
(repr of a Python float, round-trip exact). MODE:
  fll           load FILE (FLL) with pyfuzzylite's FllImporter and evaluate the engine.
  fis-fuzzylite convert FILE (FIS) with fuzzylite's own FIS importer (the C++ `fuzzylite`
                command line, Debian package fuzzylite) to FLL, then evaluate that engine in
                pyfuzzylite.
  fll-fuzzylite evaluate FILE (FLL) with the C++ `fuzzylite` command line (an FLD export);
                note that fuzzylite 6 compares with a tolerance of 1e-6.
  fis-matlab    parse FILE (FIS) here and evaluate it with the MATLAB Fuzzy Logic Toolbox
                semantics (trimf, trapmf, constant outputs, prod/min AND, wtaver), written
                from the toolbox documentation independently of sfc-tune.
  probe         print the pyfuzzylite version (exit 3 if it is missing).
Exit code 3 means a required tool is missing (the caller skips loudly).
"""
import os
import shutil
import subprocess
import sys
import tempfile


def read_points():
    pts = []
    for line in sys.stdin:
        line = line.strip()
        if line:
            a, b = line.split()
            pts.append((float(a), float(b)))
    return pts


def need_fuzzylite():
    try:
        import fuzzylite as fl  # noqa: F401
    except ImportError:
        print("pyfuzzylite is not installed (pip install pyfuzzylite)", file=sys.stderr)
        sys.exit(3)
    return fl


def eval_fll_text(text, pts):
    fl = need_fuzzylite()
    engine = fl.FllImporter().from_string(text)
    ready = engine.is_ready()
    if isinstance(ready, tuple):  # pyfuzzylite 7 returns (ready, status)
        ready = ready[0]
    if not ready:
        print("engine not ready", file=sys.stderr)
        sys.exit(1)
    e = engine.input_variable(0)
    de = engine.input_variable(1)
    u = engine.output_variable(0)
    try:
        import numpy as np
        # pyfuzzylite 8 evaluates arrays of inputs at once.
        e.value = np.array([p[0] for p in pts], dtype=float)
        de.value = np.array([p[1] for p in pts], dtype=float)
        engine.process()
        vals = np.atleast_1d(np.asarray(u.value, dtype=float))
        if vals.shape == (len(pts),):
            return [float(v) for v in vals]
    except Exception:  # older pyfuzzylite: one point at a time
        pass
    out = []
    for x1, x2 in pts:
        e.value = x1
        de.value = x2
        engine.process()
        v = u.value
        out.append(float(v.item() if hasattr(v, "item") else v))
    return out


def run_fuzzylite_cli(args, out_name, inputs=None):
    """Runs the fuzzylite command line with `args`, in which "{out}" stands for a temporary
    file `out_name` and "{in}" for a temporary file holding the text `inputs`; returns the
    text fuzzylite wrote to "{out}". Exits 3 when the command is not installed."""
    exe = shutil.which("fuzzylite")
    if exe is None:
        print("the fuzzylite command line (Debian package fuzzylite) is not installed", file=sys.stderr)
        sys.exit(3)
    with tempfile.TemporaryDirectory() as d:
        paths = {"{out}": os.path.join(d, out_name), "{in}": os.path.join(d, "in.fld")}
        if inputs is not None:
            with open(paths["{in}"], "w") as f:
                f.write(inputs)
        subprocess.run([exe] + [paths.get(a, a) for a in args],
                       check=True, stdout=subprocess.DEVNULL)
        with open(paths["{out}"]) as f:
            return f.read()


def fis_via_fuzzylite(path):
    return run_fuzzylite_cli(["-i", path, "-if", "fis", "-o", "{out}", "-of", "fll", "-decimals", "17"],
                             "engine.fll")


def fll_via_fuzzylite_cli(path, pts):
    text = run_fuzzylite_cli(["-i", path, "-if", "fll", "-o", "{out}", "-of", "fld", "-d", "{in}",
                              "-decimals", "17", "-dheader", "false", "-dinputs", "false"],
                             "out.fld", "e de\n" + "".join("%r %r\n" % p for p in pts))
    return [float(line.split()[-1]) for line in text.splitlines() if line.strip()]


def parse_fis(path):
    """Returns {section: [(key, value)]} of a FIS file."""
    sections, cur = {}, None
    with open(path) as f:
        for raw in f:
            line = raw.strip()
            if not line or line.startswith("%"):
                continue
            if line.startswith("[") and line.endswith("]"):
                cur = line[1:-1]
                sections[cur] = []
            elif cur == "Rules":
                sections[cur].append(("rule", line))
            else:
                k, v = line.split("=", 1)
                sections[cur].append((k.strip(), v.strip()))
    return sections


def nums(s):
    return [float(t) for t in s.strip().strip("[]").split()]


def trimf(x, a, b, c):
    # MATLAB trimf: max(min((x-a)/(b-a), (c-x)/(c-b)), 0), with a == b or b == c handled.
    left = 1.0 if x >= b else ((x - a) / (b - a) if x > a else 0.0)
    right = 1.0 if x <= b else ((c - x) / (c - b) if x < c else 0.0)
    return min(left, right)


def trapmf(x, a, b, c, d):
    # MATLAB trapmf: min(y1, y2); y1 = 1 for x >= b, (x-a)/(b-a) on [a, b), 0 below a;
    # y2 = 1 for x <= c, (d-x)/(d-c) on (c, d], 0 above d.
    y1 = 1.0 if x >= b else ((x - a) / (b - a) if x >= a else 0.0)
    y2 = 1.0 if x <= c else ((d - x) / (d - c) if x <= d else 0.0)
    return min(y1, y2)


def eval_fis_matlab(path, pts):
    s = parse_fis(path)
    system = dict(s["System"])
    assert system["Type"].strip("'") == "sugeno", system["Type"]
    assert system["DefuzzMethod"].strip("'") == "wtaver", system["DefuzzMethod"]
    andm = system["AndMethod"].strip("'")
    tnorm = {"prod": lambda a, b: a * b, "min": min}[andm]
    inputs = []
    for i in (1, 2):
        mfs = []
        for k, v in s["Input%d" % i]:
            if k.startswith("MF"):
                _name, rest = v.split(":", 1)
                kind, params = rest.split(",", 1)
                mfs.append((kind.strip("'"), nums(params)))
        inputs.append(mfs)
    outs = []
    for k, v in s["Output1"]:
        if k.startswith("MF"):
            _name, rest = v.split(":", 1)
            kind, params = rest.split(",", 1)
            assert kind.strip("'") == "constant"
            outs.append(nums(params)[0])
    rules = []
    for _k, line in s["Rules"]:
        ants, rest = line.split(",", 1)
        i1, i2 = [int(t) for t in ants.split()]
        out = int(rest.split("(")[0])
        weight = float(rest.split("(")[1].split(")")[0])
        conn = int(rest.split(":")[1])
        assert conn == 1
        rules.append((i1, i2, out, weight))

    def mu(mf, x):
        kind, p = mf
        return trimf(x, *p) if kind == "trimf" else trapmf(x, *p)

    res = []
    for x1, x2 in pts:
        num = den = 0.0
        for i1, i2, o, wgt in rules:
            w = wgt * tnorm(mu(inputs[0][i1 - 1], x1), mu(inputs[1][i2 - 1], x2))
            num += w * outs[o - 1]
            den += w
        res.append(num / den)
    return res


def main():
    if len(sys.argv) < 2:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    mode = sys.argv[1]
    if mode == "probe":
        fl = need_fuzzylite()
        print(fl.__version__)
        return
    path = sys.argv[2]
    if mode == "fis-fuzzylite":
        need_fuzzylite()
        text = fis_via_fuzzylite(path)
        out = eval_fll_text(text, read_points())
    elif mode == "fll":
        with open(path) as f:
            out = eval_fll_text(f.read(), read_points())
    elif mode == "fll-fuzzylite":
        out = fll_via_fuzzylite_cli(path, read_points())
    elif mode == "fis-matlab":
        out = eval_fis_matlab(path, read_points())
    else:
        print("unknown mode " + mode, file=sys.stderr)
        sys.exit(2)
    sys.stdout.write("".join(repr(y) + "\n" for y in out))


if __name__ == "__main__":
    main()
