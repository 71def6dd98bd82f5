"""Damaged copies of a file, and a harness that reads them in capped subprocesses.

Used by test_untrusted.py. A damaged copy is what files really suffer: a cut (at every record
boundary of an MCAP log and at random), flipped bytes, and every length field set to 0, to its
maximum and to just past the file's end, including the length fields inside compressed chunks
(decompressed, changed, compressed again, with the chunk's sizes and CRC made to match so that
the damage reaches the record parser). Every reader runs in a subprocess under RLIMIT_AS and a
timeout: an abort, a crash or an allocation failure is a signal or a non-zero rc there, a hang a
timeout, and none of them takes the test process down.
"""
from __future__ import annotations

import json
import os
import random
import resource
import struct
import subprocess
import sys
import zlib
from typing import Iterator

LIMIT_AS = 1 << 30  # bytes of address space a reader may use
TIMEOUT = 120  # seconds for one worker batch or one CLI call

MAGIC = b"\x89MCAP0\r\n"
OP_HEADER, OP_FOOTER, OP_SCHEMA, OP_CHANNEL, OP_CHUNK, OP_STATISTICS, OP_METADATA = 1, 2, 3, 4, 6, 0x0B, 0x0C


def _u32(b: bytes, p: int) -> int:
    return struct.unpack_from("<I", b, p)[0]


def records(b: bytes, start: int = len(MAGIC), end: int | None = None) -> list[tuple[int, int, int]]:
    """(offset, opcode, body length) of each whole record from `start`, stopping after a footer."""
    end = len(b) if end is None else end
    out, at = [], start
    while at + 9 <= end:
        op = b[at]
        n = struct.unpack_from("<Q", b, at + 1)[0]
        if at + 9 + n > end:
            break
        out.append((at, op, n))
        at += 9 + n
        if op == OP_FOOTER:
            break
    return out


def length_fields(b: bytes, start: int = len(MAGIC), end: int | None = None) -> list[tuple[int, int]]:
    """(offset, width) of every length field in the records from `start`: each record's own length,
    the string and map lengths of the records that hold them, a chunk's two sizes."""
    fields: list[tuple[int, int]] = []

    def string(p: int) -> int:
        fields.append((p, 4))
        return p + 4 + _u32(b, p)

    def string_map(p: int) -> int:
        fields.append((p, 4))
        stop = p + 4 + _u32(b, p)
        p += 4
        while p < stop:
            p = string(string(p))
        return stop

    for at, op, _n in records(b, start, end):
        fields.append((at + 1, 8))
        body = at + 9
        if op == OP_HEADER:
            string(string(body))
        elif op == OP_SCHEMA:
            p = string(string(body + 2))
            fields.append((p, 4))
        elif op == OP_CHANNEL:
            string_map(string(string(body + 4)))
        elif op == OP_METADATA:
            string_map(string(body))
        elif op == OP_CHUNK:
            fields.append((body + 16, 8))  # uncompressed size
            p = string(body + 28)  # compression
            fields.append((p, 8))  # compressed size
        elif op == OP_STATISTICS:
            fields.append((body + 8 + 2 + 4 + 4 + 4 + 4 + 8 + 8, 4))  # channel message counts
    return fields


def _set(b: bytes, p: int, width: int, value: int) -> bytes:
    value &= (1 << (8 * width)) - 1
    return b[:p] + value.to_bytes(width, "little") + b[p + width:]


def _chunks(b: bytes) -> list[tuple[int, int, str, int, int]]:
    """(offset, body length, compression, start of the compressed data, its length) of each chunk."""
    out = []
    for at, op, n in records(b):
        if op == OP_CHUNK:
            body = at + 9
            clen = _u32(b, body + 28)
            comp = b[body + 32: body + 32 + clen].decode()
            size_at = body + 32 + clen
            csize = struct.unpack_from("<Q", b, size_at)[0]
            out.append((at, n, comp, size_at + 8, csize))
    return out


def _rechunk(b: bytes, chunk: tuple[int, int, str, int, int], plain: bytes, zstd) -> bytes:
    """`b` with one chunk's records replaced by `plain`: compressed, sizes and CRC rewritten."""
    at, n, comp, data_at, csize = chunk
    data = zstd.ZstdCompressor(level=1).compress(plain) if comp == "zstd" else plain
    body = bytearray(b[at + 9: data_at - 8])
    struct.pack_into("<Q", body, 16, len(plain))
    struct.pack_into("<I", body, 24, zlib.crc32(plain))
    body += struct.pack("<Q", len(data)) + data + b[data_at + csize: at + 9 + n]
    return b[:at] + bytes([OP_CHUNK]) + struct.pack("<Q", len(body)) + bytes(body) + b[at + 9 + n:]


def damaged_logs(b: bytes, seed: int = 7) -> Iterator[tuple[str, bytes]]:
    """(name, bytes) of damaged copies of the MCAP file `b`."""
    rng = random.Random(seed)
    recs = records(b)
    for at, op, _n in recs:
        yield f"cut-before-op{op:02x}@{at}", b[:at]
        yield f"cut-inside-op{op:02x}@{at}", b[: at + 5]
    for p in sorted(rng.sample(range(len(MAGIC), len(b)), 40)):
        yield f"cut@{p}", b[:p]
    for k in range(60):
        p = rng.randrange(len(MAGIC), len(b))
        yield f"flip{k}@{p}", b[:p] + bytes([b[p] ^ (1 << rng.randrange(8))]) + b[p + 1:]
    for p, width in length_fields(b):
        yield f"len0@{p}", _set(b, p, width, 0)
        yield f"lenmax@{p}", _set(b, p, width, -1)
        yield f"lenpast@{p}", _set(b, p, width, len(b) - (p + width) + 1)
    try:
        import zstandard as zstd
    except ImportError:  # the chunk-inner damage needs a zstd encoder; the rest does not
        return
    for chunk in _chunks(b)[:3]:
        at, n, comp, data_at, csize = chunk
        raw = b[data_at: data_at + csize]
        plain = zstd.ZstdDecompressor().decompress(raw, max_output_size=64 << 20) if comp == "zstd" else raw
        for p, width in length_fields(plain, 0):
            for tag, value in (("0", 0), ("max", -1), ("past", len(plain) - (p + width) + 1)):
                yield f"chunk@{at}-len{tag}@{p}", _rechunk(b, chunk, _set(plain, p, width, value), zstd)
        # A chunk that declares a huge uncompressed size (over the limit, and within it).
        for size in (1 << 40, (64 << 20) - 1):
            body = bytearray(b[at + 9: at + 9 + n])
            struct.pack_into("<Q", body, 16, size)
            yield f"chunk@{at}-declares{size}", b[: at + 9] + bytes(body) + b[at + 9 + n:]


def limit_memory() -> None:
    """preexec_fn of every reader's subprocess: RLIMIT_AS of LIMIT_AS."""
    resource.setrlimit(resource.RLIMIT_AS, (LIMIT_AS, LIMIT_AS))


def capped_env() -> dict[str, str]:
    """The readers' environment: one BLAS thread, two malloc arenas (address space, not memory,
    is what RLIMIT_AS counts, and each arena reserves 64 MiB of it)."""
    env = dict(os.environ)
    env.update(OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MALLOC_ARENA_MAX="2", RUST_BACKTRACE="0")
    return env


WORKER = r"""
import json, resource, sys, warnings
import rafsmc_rs
kind = sys.argv[1]
for line in sys.stdin:
    job = json.loads(line)
    out = {"name": job["name"]}
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            value = getattr(sys.modules["__main__"], "run_" + kind)(job)
        out["ok"] = value
        out["warnings"] = [str(w.message) for w in caught]
    except Exception as e:
        out["error"] = type(e).__name__
        out["message"] = str(e)
    out["maxrss_kb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    print(json.dumps(out), flush=True)
"""


def run_worker(kind: str, body: str, jobs: list[dict]) -> tuple[list[dict], str]:
    """Runs `jobs` (dicts with a `name`) through `run_<kind>(job)`, defined in `body`, in capped
    subprocesses. Returns one result dict per job and a description of any job that did not end
    in a result or an exception (a signal, a non-zero rc or a timeout), "" when there is none.
    A worker that dies is restarted after the job it died on, so every job is tried."""
    script = body + WORKER
    results: list[dict] = []
    failures: list[str] = []
    todo = list(jobs)
    while todo:
        feed = "".join(json.dumps(j) + "\n" for j in todo)
        try:
            p = subprocess.run([sys.executable, "-c", script, kind], input=feed, capture_output=True, text=True,
                               timeout=TIMEOUT, preexec_fn=limit_memory, env=capped_env())
            stdout, rc, stderr = p.stdout, p.returncode, p.stderr
        except subprocess.TimeoutExpired as e:
            stdout = e.stdout.decode() if isinstance(e.stdout, bytes) else (e.stdout or "")
            rc, stderr = "timeout", ""
        done = [json.loads(line) for line in stdout.splitlines() if line.startswith("{")]
        results += done
        todo = todo[len(done):]
        if todo:  # the worker ended before this job's line: it died on it
            failures.append(f"{todo[0]['name']}: rc {rc}: {stderr[-400:]}")
            todo = todo[1:]
        elif rc != 0:
            failures.append(f"worker rc {rc} after its last job: {stderr[-400:]}")
    return results, "\n".join(failures)


def run_cli(args: list[str]) -> subprocess.CompletedProcess | str:
    """One CLI call under the cap; the process, or "timeout"."""
    try:
        return subprocess.run(args, capture_output=True, text=True, timeout=TIMEOUT, preexec_fn=limit_memory,
                              env=capped_env())
    except subprocess.TimeoutExpired:
        return "timeout"


def mutations(text: str, n: int, seed: int) -> list[str]:
    """`n` malformed variants of a text file: cuts, deleted and duplicated spans, flipped and
    inserted characters, numbers replaced by extreme ones, brackets unbalanced."""
    rng = random.Random(seed)
    nasty = ["1e309", "-1e309", "nan", "inf", "1" * 400, "0", "-0", "\x00", "[", "]", "{", "}", '"', "'",
             "=", ",", "\n", "\ufeff", "é", "9" * 30, "-" * 3, "[[[[[[[[", "]]]]"]
    out = []
    for k in range(n):
        s = text
        for _ in range(1 + k % 3):
            i = rng.randrange(len(s) + 1)
            j = min(len(s), i + rng.randrange(1, 40))
            op = rng.randrange(6)
            if op == 0:
                s = s[:i]
            elif op == 1:
                s = s[:i] + s[j:]
            elif op == 2:
                s = s[:j] + s[i:j] * rng.randrange(2, 50) + s[j:]
            elif op == 3 and s:
                i = min(i, len(s) - 1)
                s = s[:i] + chr((ord(s[i]) ^ (1 << rng.randrange(7))) or 1) + s[i + 1:]
            elif op == 4:
                s = s[:i] + rng.choice(nasty) + s[i:]
            else:
                digits = [m for m in range(len(s)) if s[m].isdigit()]
                if digits:
                    m = rng.choice(digits)
                    s = s[:m] + rng.choice(nasty) + s[m + 1:]
        out.append(s)
    return out
