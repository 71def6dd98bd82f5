"""A battery of bad inputs for rafsmc_rs, run in a child process by test_hardening.py.

Prints one JSON line: {"checked": N, "failures": [...]}. A crash of the child (a Rust panic that
escaped, a segfault) shows up as a non-zero exit code in the parent.
"""
import copy
import json
import math

import numpy as np

import rafsmc_rs

checked = 0
failures = []


def expect(what, needle, fn, exc=(ValueError, TypeError)):
    global checked
    checked += 1
    try:
        fn()
    except exc as e:
        if needle not in str(e):
            failures.append(f"{what}: message does not name {needle!r}: {e}")
    except BaseException as e:  # PanicException and the like derive from BaseException
        failures.append(f"{what}: raised {type(e).__name__}: {e}")
    else:
        failures.append(f"{what}: accepted")


FIELDS = [  # path, rule, length (0 = scalar)
    ("arm.link_length", "pos", 3), ("arm.com_distance", "pos", 3), ("arm.link_mass", "pos", 3),
    ("arm.link_inertia", "pos", 3), ("arm.rotor_mass", "nonneg", 3), ("arm.rotor_inertia", "nonneg", 3),
    ("arm.gear_ratio", "finite", 3), ("arm.gravity", "nonneg", 0),
    ("uncertainty.friction.viscous", "nonneg", 3), ("uncertainty.friction.coulomb", "nonneg", 3),
    ("uncertainty.disturbance.offset", "finite", 3), ("uncertainty.disturbance.amplitude", "finite", 3),
    ("uncertainty.link3_change.to.mass", "pos", 0), ("uncertainty.link3_change.to.inertia", "pos", 0),
    ("uncertainty.link3_change.to.com_distance", "pos", 0), ("uncertainty.onset.time", "finite", 0),
    ("sim.dt", "pos", 0), ("sim.duration", "pos", 0), ("sim.substeps", "count", 0),
    ("sim.log_every", "count", 0), ("sim.max_abs_q", "pos", 0), ("sim.max_abs_qd", "pos", 0),
    ("controller.gain_range", "range", 2), ("controller.slope_range", "range", 2), ("controller.g", "pos", 3),
]


def set_path(d, path, value):
    keys = path.split(".")
    for k in keys[:-1]:
        d = d[k]
    d[keys[-1]] = value


def get_path(d, path):
    for k in path.split("."):
        d = d[k]
    return d


def bad_values(rule, length, current):
    scalars = [("nan", math.nan), ("inf", math.inf), ("-inf", -math.inf), ("string", "x"), ("None", None)]
    if rule in ("pos", "range"):
        scalars += [("0", 0.0), ("-1", -1.0)]
    if rule == "nonneg":
        scalars += [("-1", -1.0)]
    if rule == "count":
        scalars = [("0", 0), ("-1", -1), ("1.5", 1.5), ("string", "x"), ("nan", math.nan)]
    if length == 0:
        return scalars
    out = []
    for name, v in scalars:
        a = list(current)
        a[-1] = v
        out.append((f"element {name}", a))
    out += [("too short", list(current)[:-1]), ("too long", list(current) + [1.0]), ("scalar", 1.0),
            ("numpy (3, 1)", np.ones((length, 1)).tolist())]
    if rule == "range":
        out.append(("inverted", [current[1], current[0]]))
    return out


base = rafsmc_rs.paper_scenario("tracking", "rafsmc-k-lambda")
for path, rule, length in FIELDS:
    for name, value in bad_values(rule, length, get_path(base, path)):
        s = copy.deepcopy(base)
        set_path(s, path, value)
        expect(f"Simulation {path} = {name}", path.split(".")[-1], lambda s=s: rafsmc_rs.Simulation(s))

for table in ["arm", "uncertainty", "uncertainty.friction", "uncertainty.disturbance", "uncertainty.link3_change",
              "uncertainty.onset", "reference", "controller", "sim", "initial"]:
    s = copy.deepcopy(base)
    get_path(s, table)["bogus_key"] = 1
    expect(f"unknown key in {table}", "bogus_key", lambda s=s: rafsmc_rs.Simulation(s))
    s = copy.deepcopy(base)
    set_path(s, table, 7)
    expect(f"{table} = 7", table.split(".")[-1], lambda s=s: rafsmc_rs.Simulation(s))
s = copy.deepcopy(base)
s["bogus_key"] = 1
expect("unknown top-level key", "bogus_key", lambda: rafsmc_rs.Simulation(s))
for path, value in [("controller.kind", "pid"), ("reference.kind", "spiral"), ("initial.kind", "random"),
                    ("uncertainty.onset.mode", "later"), ("controller.estimator_rate", "fast"),
                    ("controller.slope_rule", "sideways")]:
    s = copy.deepcopy(base)
    set_path(s, path, value)
    expect(f"{path} = {value}", value, lambda s=s: rafsmc_rs.Simulation(s))
expect("scenario not a dict", "scenario", lambda: rafsmc_rs.Simulation([1, 2]))
expect("paper_scenario experiment", "juggling", lambda: rafsmc_rs.paper_scenario("juggling", "smc"))
expect("paper_scenario controller", "pid", lambda: rafsmc_rs.paper_scenario("tracking", "pid"))

# Vectors into the arm model and step().
arm = rafsmc_rs.Arm()
bad_vectors = [("(2,)", np.zeros(2)), ("(3, 1)", np.zeros((3, 1))), ("(4,)", np.zeros(4)), ("()", np.float64(1.0)),
               ("[]", []), ("nan", [0.0, math.nan, 0.0]), ("inf", [math.inf, 0.0, 0.0]), ("string", "abc"),
               ("None", None), ("dict", {"a": 1}), ("strings", ["a", "b", "c"])]
ok = np.zeros(3)
for name, v in bad_vectors:
    expect(f"mass_matrix(q={name})", "q", lambda v=v: arm.mass_matrix(v))
    expect(f"gravity(q={name})", "q", lambda v=v: arm.gravity(v))
    expect(f"coriolis_matrix(qd={name})", "qd", lambda v=v: arm.coriolis_matrix(ok, v))
    expect(f"forward_dynamics(tau={name})", "tau", lambda v=v: arm.forward_dynamics(ok, ok, v))
    expect(f"inverse_dynamics(qdd={name})", "qdd", lambda v=v: arm.inverse_dynamics(ok, ok, v))
    sim = rafsmc_rs.Simulation({"sim": {"duration": 0.01}})
    sim.reset()
    if v is not None:  # step(None) means "use the scenario's controller"
        expect(f"step(tau={name})", "tau", lambda v=v: sim.step(v))
for key in ["link_mass", "link_length", "com_distance", "link_inertia"]:
    p = rafsmc_rs.paper_arm()
    p[key] = [1.0, -1.0, 1.0]
    expect(f"Arm({key} negative)", key, lambda p=p: rafsmc_rs.Arm(p))
p = rafsmc_rs.paper_arm()
p["gravity"] = math.nan
expect("Arm(gravity nan)", "gravity", lambda: rafsmc_rs.Arm(p))

# Fuzzy systems.
for args, needle in [((10.0, 5.0), "gain_range[1]"), ((-1.0, 5.0), "gain_range[0]"), ((math.nan, 1.0), "gain_range[0]"),
                     ((1.0, math.inf), "gain_range[1]")]:
    expect(f"gain_tuner{args}", needle, lambda a=args: rafsmc_rs.FuzzySystem.gain_tuner(*a))
    expect(f"slope_tuner{args}", needle.replace("gain", "slope"), lambda a=args: rafsmc_rs.FuzzySystem.slope_tuner(*a))
expect("slope_tuner rule", "shrink|grow", lambda: rafsmc_rs.FuzzySystem.slope_tuner(1.0, 2.0, "sideways"))
f = rafsmc_rs.FuzzySystem.fsmc()
expect("evaluate(nan, 0)", "x1", lambda: f.evaluate(math.nan, 0.0))
expect("evaluate(0, nan)", "x2", lambda: f.evaluate(0.0, math.nan))
expect("evaluate_many shapes", "same shape", lambda: f.evaluate_many(np.zeros(3), np.zeros(2)))
expect("surface(1, 5)", "surface", lambda: f.surface(1, 5))
good = f.to_dict()
for name, mutate, needle in [
    ("empty table", lambda d: d.update(table=[]), "fuzzy.table"),
    ("short row", lambda d: d["table"].__setitem__(0, [0, 1]), "fuzzy.table"),
    ("bad index", lambda d: d["table"][0].__setitem__(0, 9), "fuzzy.rules"),
    ("empty rules", lambda d: (d.pop("table"), d.update(rules=[])), "fuzzy.rules"),
    ("both", lambda d: d.update(rules=[{"if1": 0, "if2": 0, "then": 0}]), "fuzzy.rules"),
    ("inverted range", lambda d: d["input1"].update(min=1.0, max=-1.0), "fuzzy.variable.max"),
    ("nan range", lambda d: d["output"].update(min=math.nan), "fuzzy.variable.min"),
    ("resolution 0", lambda d: d.update(defuzzifier={"kind": "centroid", "resolution": 0}), "resolution"),
    ("unknown key", lambda d: d.update(colour=1), "colour"),
    ("bad triangle", lambda d: d["input1"].update(terms=[{"shape": "triangle", "a": 1.0, "b": 0.0, "c": 2.0}] * 7), "fuzzy.variable.terms"),
    ("wrong term count", lambda d: d["input1"].update(terms=[{"shape": "triangle", "a": 0.0, "b": 0.5, "c": 1.0}] * 3), "fuzzy.input1.terms"),
]:
    d = copy.deepcopy(good)
    mutate(d)
    expect(f"FuzzySystem.from_dict({name})", needle, lambda d=d: rafsmc_rs.FuzzySystem.from_dict(d))

# Batches.
for threads, needle in [(0, "threads"), (-2, "threads"), ("x", "threads")]:
    expect(f"rollouts(threads={threads})", needle, lambda t=threads: rafsmc_rs.rollouts([], threads=t))
expect("rollouts(not a list)", "scenarios", lambda: rafsmc_rs.rollouts("abc"))
s = copy.deepcopy(base)
s["sim"]["dt"] = -1.0
expect("rollouts(bad item)", "scenarios[1]", lambda: rafsmc_rs.rollouts([base, s]))

sim = rafsmc_rs.Simulation({"sim": {"duration": 2e-5}})
sim.reset()
sim.step()
expect("step after done", "ended", lambda: sim.step(), exc=(RuntimeError,))
expect("read_log(missing)", "missing.mcap", lambda: rafsmc_rs.read_log("/nonexistent/missing.mcap"), exc=(OSError,))

print(json.dumps({"checked": checked, "failures": failures}))
