"""Files and objects nobody vetted: damaged logs, malformed scenario and fuzzy files and Python
objects nested 10⁵ deep end in a result or an exception, never a signal, a hang or an allocation
failure. Every reader runs in a subprocess under RLIMIT_AS = 1 GiB and a timeout (damage.py)."""
import json
import math
import pathlib
import subprocess
import sys

import pytest

import rafsmc_rs
from conftest import ROOT, short
import damage

BIN = ROOT / "target" / "release" / "rafsmc"

LOG_READERS = r"""
import rafsmc_rs
def run_log(job):
    out = {}
    run = rafsmc_rs.read_log(job["path"])
    out["samples"] = len(run.t)
    return out
def run_recover(job):
    r = rafsmc_rs.recover_log(job["path"], job["out"])
    back = rafsmc_rs.read_log(job["out"])  # what recover writes is a finished, readable log
    return {"samples": r["samples"], "read_back": len(back.t), "problem": r["problem"]}
"""


@pytest.fixture(scope="module")
def damaged(tmp_path_factory):
    """A 0.3 s logged run in chunks of 0.05 s and its damaged copies, as files."""
    d = tmp_path_factory.mktemp("damaged")
    log = d / "run.mcap"
    sc = short(rafsmc_rs.paper_scenario("tracking", "rafsmc-k-lambda"), 0.3)
    rafsmc_rs.Simulation(sc).run(log=str(log), chunk_seconds=0.05)
    original = log.read_bytes()
    files = []
    for name, data in damage.damaged_logs(original):
        p = d / f"{name}.mcap"
        p.write_bytes(data)
        files.append(p)
    return original, files


def _check_outcomes(results, files, reader):
    """Every job ended in a value or a ValueError/OSError naming its file; returns the values."""
    by_name = {r["name"]: r for r in results}
    assert len(by_name) == len(files), f"{reader}: {len(files) - len(by_name)} jobs without a result"
    values = []
    for p in files:
        r = by_name[p.stem]
        if "error" in r:
            assert r["error"] in ("ValueError", "OSError"), f"{reader} {p.name}: {r['error']}: {r['message']}"
            assert str(p.parent) in r["message"] or p.name in r["message"], f"{reader} {p.name}: {r['message']}"
        else:
            values.append(r)
    return values


def test_damaged_logs_are_read_or_refused_by_read_log_and_recover_log(damaged):
    original, files = damaged
    assert len(files) >= 200
    jobs = [{"name": p.stem, "path": str(p), "out": str(p.with_suffix(".recovered"))} for p in files]
    for kind in ("log", "recover"):
        results, failures = damage.run_worker(kind, LOG_READERS, jobs)
        assert failures == "", f"{kind}: a reader died, hung or ran out of memory:\n{failures}"
        ok = _check_outcomes(results, files, kind)
        # Peak resident memory of a worker, all its files read: what the bounds let a file make a
        # reader hold (64 × a file of tens of kB, plus what its chunks really decompress to) is a
        # few MB beyond the interpreter and numpy.
        peak_mb = max(r["maxrss_kb"] for r in results) / 1024
        print(f"{kind}: {len(files)} damaged logs, {len(ok)} read, peak RSS {peak_mb:.0f} MB")
        assert peak_mb < 300
        # Real reading, not blanket refusal: many damaged files give a prefix, with a warning
        # that names the damaged record's byte offset or the file's end.
        assert 40 <= len(ok) < len(files), (kind, len(ok))
        if kind == "log":
            warned = [r for r in ok if any("truncated log" in w for w in r["warnings"])]
            assert len(warned) >= 40
            assert all("byte" in w for r in warned for w in r["warnings"]), [r["warnings"] for r in warned][:3]
            assert max(r["ok"]["samples"] for r in ok) == 301  # damage in the summary loses nothing
        else:
            assert all(r["ok"]["read_back"] == r["ok"]["samples"] for r in ok)


@pytest.mark.skipif(not BIN.exists(), reason="target/release/rafsmc not built (cargo build --release)")
def test_damaged_logs_are_replayed_or_refused_by_the_cli(damaged):
    _, files = damaged
    codes = {}
    for p in files:
        for args in (["replay", str(p)], ["recover", str(p), str(p.with_suffix(".cli.mcap"))]):
            r = damage.run_cli([str(BIN), *args])
            assert r != "timeout", f"rafsmc {' '.join(args)}: no answer in {damage.TIMEOUT} s"
            # 0: replayed / recovered; 1: a replay mismatch; 2: an error. A panic is 101, a
            # signal negative.
            assert r.returncode in (0, 1, 2), f"rafsmc {' '.join(args)}: rc {r.returncode}\n{r.stderr[-600:]}"
            assert "panicked" not in r.stderr
            if r.returncode == 2:
                assert p.stem in r.stderr, r.stderr
            codes[r.returncode] = codes.get(r.returncode, 0) + 1
    assert codes.get(0, 0) >= 80 and codes.get(2, 0) >= 40, codes


def _leaf_paths(x, path=()):
    if isinstance(x, dict):
        for k, v in x.items():
            yield from _leaf_paths(v, path + (k,))
    elif isinstance(x, list) and x and any(isinstance(v, (dict, list)) for v in x):
        for i, v in enumerate(x):
            yield from _leaf_paths(v, path + (i,))
    else:
        yield path


DEEP = r"""
import json, sys
import rafsmc_rs, rafsmc_rs.study
from rafsmc_rs.gym import ArmEnv

def deep_list(n):
    root = cur = []
    for _ in range(n):
        nxt = []
        cur.append(nxt)
        cur = nxt
    return root

def deep_dict(n):
    root = cur = {}
    for _ in range(n):
        nxt = {}
        cur["a"] = nxt
        cur = nxt
    return root

DEEP = {"list": deep_list(100_000), "dict": deep_dict(100_000)}
results = []

def attempt(what, fn):
    try:
        fn()
        results.append({"what": what, "ok": True})
    except Exception as e:
        results.append({"what": what, "error": type(e).__name__, "message": str(e)[:300]})

def setp(d, path, value):
    for k in path[:-1]:
        d = d[k]
    d[path[-1]] = value

base = rafsmc_rs.paper_scenario("tracking", "rafsmc-k-lambda")
for path in json.loads(sys.argv[1]):
    for kind, deep in DEEP.items():
        sc = json.loads(json.dumps(base))
        setp(sc, path, deep)
        name = ".".join(map(str, path))
        attempt(f"Simulation scenario.{name} {kind}", lambda: rafsmc_rs.Simulation(sc))
        attempt(f"rollouts scenario.{name} {kind}", lambda: rafsmc_rs.rollouts([sc], threads=2))

for kind, deep in DEEP.items():
    attempt(f"Simulation root {kind}", lambda: rafsmc_rs.Simulation({"sim": deep}))
    fz = rafsmc_rs.FuzzySystem.fsmc().to_dict()
    for key in list(fz):
        d = dict(fz)
        d[key] = deep
        attempt(f"FuzzySystem.from_dict fuzzy.{key} {kind}", lambda: rafsmc_rs.FuzzySystem.from_dict(d))
    params = rafsmc_rs.paper_arm()
    for key in list(params):
        p = dict(params)
        p[key] = deep
        attempt(f"Arm params.{key} {kind}", lambda: rafsmc_rs.Arm(params=p))
    env = ArmEnv(task="tracking")
    attempt(f"ArmEnv.reset options.sim.duration {kind}", lambda: env.reset(options={"sim.duration": deep}))
    attempt(f"ArmEnv.reset options.scenario {kind}",
            lambda: env.reset(options={"scenario": {"sim": {"duration": deep}}}))
    attempt(f"ArmEnv.reset options {kind}", lambda: env.reset(options={"scenario": deep}))
    sc = json.loads(json.dumps(base))
    sc["sim"]["dt"] = deep
    attempt(f"ArmEnv scenario.sim.dt {kind}", lambda: ArmEnv(task="tracking", scenario=sc))
    attempt(f"study.monte_carlo scenario.sim.dt {kind}",
            lambda: rafsmc_rs.study.monte_carlo(sc, 2, seed=1))
print(json.dumps(results))
"""


def test_objects_nested_100000_deep_are_a_value_error_naming_the_field():
    base = rafsmc_rs.paper_scenario("tracking", "rafsmc-k-lambda")
    paths = [list(p) for p in _leaf_paths(base)]
    assert len(paths) >= 20
    p = subprocess.run([sys.executable, "-c", DEEP, json.dumps(paths)], capture_output=True, text=True,
                       timeout=600, env=damage.capped_env())
    assert p.returncode == 0, f"rc {p.returncode} (a signal is negative):\n{p.stderr[-2000:]}"
    results = json.loads(p.stdout.strip().splitlines()[-1])
    assert len(results) >= 4 * len(paths)
    for r in results:
        assert r.get("error") == "ValueError", r
        assert "nested deeper than 128 levels" in r["message"], r
        field = r["what"].split(" ")[1]
        if field.startswith(("scenario.", "fuzzy.", "params.")) and not field.startswith("scenario.sim.dt"):
            assert field in r["message"], r


def _toml(d: dict) -> str:
    """A scenario dict as TOML (inline tables; None is left out, as TOML has no null)."""
    def value(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, (int, float)):
            return repr(v) if math.isfinite(v) else ("inf" if v > 0 else "-inf")
        if isinstance(v, str):
            return json.dumps(v)
        if isinstance(v, (list, tuple)):
            return "[" + ", ".join(value(x) for x in v) + "]"
        return "{" + ", ".join(f"{key(k)} = {value(x)}" for k, x in v.items() if x is not None) + "}"

    def key(k):
        return k if k.replace("_", "").replace("-", "").isalnum() and k.isascii() else json.dumps(k)
    return "".join(f"{key(k)} = {value(v)}\n" for k, v in d.items() if v is not None)


FILE_READERS = r"""
import rafsmc_rs
def run_scenario(job):
    s = rafsmc_rs.load_scenario(job["path"])
    return {"keys": len(s)}
def run_fuzzy(job):
    text = open(job["path"], encoding="utf-8", errors="replace").read()
    f = (rafsmc_rs.FuzzySystem.from_fis if job["path"].endswith(".fis") else rafsmc_rs.FuzzySystem.from_fll)(text)
    mid = [(lo + hi) / 2 for lo, hi in f.ranges()[: len(f.inputs)]]
    return {"y": repr(f.evaluate(*mid))}
"""


def _run_files(kind, files):
    jobs = [{"name": p.stem, "path": str(p)} for p in files]
    results, failures = damage.run_worker(kind, FILE_READERS, jobs)
    assert failures == "", f"{kind}: a reader died, hung or ran out of memory:\n{failures}"
    return results


def test_malformed_scenario_files_are_read_or_refused(tmp_path):
    sc = rafsmc_rs.paper_scenario("pick-and-place", "rafsmc-k-lambda")
    texts = {"json": json.dumps(sc, indent=1), "toml": _toml(sc)}
    (tmp_path / "good.toml").write_text(texts["toml"])
    plain = json.loads(json.dumps(sc))
    assert json.loads(json.dumps(rafsmc_rs.load_scenario(tmp_path / "good.toml"))) == plain  # valid TOML
    files = []
    for ext, text in texts.items():
        variants = damage.mutations(text, 120, seed=11 if ext == "json" else 12)
        variants += [text[:k] for k in range(0, len(text), max(1, len(text) // 20))]
        variants.append("[" * 100_000 if ext == "json" else "a = " + "[" * 100_000)
        variants.append(("{\"a\":" * 50_000) if ext == "json" else "a = " + "{b = " * 50_000)
        variants.append("\x00\xff" * 1000)
        for i, v in enumerate(variants):
            p = tmp_path / f"{ext}{i}.{ext}"
            p.write_text(v, encoding="utf-8", errors="surrogatepass")
            files.append(p)
    results = _run_files("scenario", files)
    ok = _check_outcomes(results, files, "scenario")
    assert len(files) >= 200 and 0 < len(ok) < len(files) // 2


def test_malformed_fuzzy_files_are_read_or_refused(tmp_path):
    texts = {
        "fll_fsmc": rafsmc_rs.FuzzySystem.fsmc().to_fll(),
        "fll_tuner": rafsmc_rs.FuzzySystem.gain_tuner(10, 60).to_fll(),
    }
    for p in sorted((ROOT / "tests" / "data" / "fuzzy").iterdir()):
        if p.suffix in (".fll", ".fis"):
            texts[f"{p.suffix[1:]}_{p.stem}"] = p.read_text(encoding="utf-8-sig")
    try:  # a few of fuzzylite's own examples, read from the installed package (never copied here)
        import fuzzylite
        examples = sorted((pathlib.Path(fuzzylite.__file__).parent / "examples").rglob("*.fll"))
        for p in examples[::12]:
            texts[f"fll_fuzzylite_{p.stem}"] = p.read_text()
    except ImportError:
        pass
    files = []
    for name, text in texts.items():
        ext = name.split("_")[0]
        variants = damage.mutations(text, 40, seed=len(name))
        variants.append(text.replace("\n", "\n" * 2) * 50)  # a long file of repeats
        for i, v in enumerate(variants):
            p = tmp_path / f"{name}{i}.{ext}"
            p.write_text(v, encoding="utf-8", errors="surrogatepass")
            files.append(p)
    results = _run_files("fuzzy", files)
    by = {r["name"]: r for r in results}
    assert len(by) == len(files) >= 200
    for p in files:
        r = by[p.stem]
        assert "ok" in r or r["error"] == "ValueError", r
    assert 0 < sum("ok" in r for r in results) < len(files)
