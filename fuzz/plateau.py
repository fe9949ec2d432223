#!/usr/bin/env python3
"""Runs one cargo-fuzz target until its coverage stops growing (or a time cap), then prints and
logs what the run reached.

libFuzzer stops on a time cap (-max_total_time) but not on a plateau. This runs
`cargo +nightly fuzz run -O TARGET CORPUS SEEDS -- ...`, follows libFuzzer's status lines
(`#N NEW cov: C ft: F corp: K/S ...`) and interrupts the fuzzer (SIGINT, so that it writes its
final statistics) once `--plateau` seconds pass without a new edge (cov). A crash, leak,
timeout or out-of-memory found by libFuzzer ends the run with libFuzzer's own exit status, and
its input stays in fuzz/artifacts/TARGET/.

Used by `make fuzz` (FUZZ_SECONDS, FUZZ_PLATEAU). Each run appends one JSON line to `--log`.
A target with a dictionary in fuzz/dict/ (written by fuzz/dictionary.py) gets it as `-dict=`, and one
with a grown corpus in fuzz/grown/ (kept by fuzz/grown.py) gets that folder as a second seed folder.
The fuzzer runs from the repository root, as `make test`'s smoke of the same harnesses does (cargo
test runs there), so a path that an input names relative to it resolves in both: a tune part's
arm names its URDF as robots/pneumatic_arm.urdf. `--corpus` and `--seeds` are relative to fuzz/,
as cargo fuzz's are.

`--own-plateau SECONDS` also stops the run once the project's own code (perceive's sources, not
its dependencies; fuzz/own_coverage.py --edges) has gained no edge for that long, even while the
parsers it links still gain. Once the corpus is loaded, and then every `--own-every` seconds,
a second process runs the seed folders and the inputs that this run has added so far once
(`-runs=0 -print_coverage=1`) and sums the edges it covers in the project's sources. The
working corpus's older inputs are left out: `grown.py pack` keeps an input for each of their
features in grown/NAME, a seed folder. Where it has not, the sum falls short of the corpus's,
but it still grows whenever the corpus's does (an input that reaches an edge new to the corpus
reaches one new to the seeds), so a sum that stays the same is a plateau of the project's own
code. What the plateau watches is the edges of the project's own lines after inlining: the sum
counts a function by the source of its definition, so the standard library's and the parsers'
code that the optimizer inlined into a function of perceive's counts in it, and grows as they
do; libFuzzer names the source of each uncovered edge after inlining, and the binary's table of
edges names every edge the same way (own_coverage.py's `edge_sources`, symbolized once per run),
so the edges of perceive's own lines gained since the first measure are counted apart
(`own_source_gains`), and it is their count that must stay the same. The run's JSON line gets
each measure (seconds of fuzzing, edges, own lines' edges gained since the first measure).
"""

import argparse
import json
import os
import queue
import re
import signal
import subprocess
import sys
import tempfile
import threading
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from own_coverage import FUZZ_BINARY, measure_edges, own_source_gains  # noqa: E402

STATUS = re.compile(
    r"^#(\d+)\s+(\w+)\s+cov: (\d+) ft: (\d+) corp: (\d+)/(\S+)"
)
EXECUTED = re.compile(r"stat::number_of_executed_units: (\d+)")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--target", required=True, help="cargo-fuzz target name")
    parser.add_argument("--corpus", required=True, help="working corpus directory (grows)")
    parser.add_argument("--seeds", required=True, help="seed corpus directory (read only)")
    parser.add_argument(
        "--max-seconds", type=int, required=True, help="time cap of the run (s)"
    )
    parser.add_argument(
        "--plateau",
        type=int,
        default=0,
        help="stop after this many seconds without a new edge (0: run to the cap)",
    )
    parser.add_argument("--log", help="append a JSON line with the run's figures here")
    parser.add_argument(
        "--binary",
        help="run this built fuzz binary directly instead of `cargo fuzz run` (no rebuild, so a "
        "long run keeps the code it started with while the sources change)",
    )
    parser.add_argument(
        "--no-dictionary",
        action="store_true",
        help="do not pass fuzz/dict/TARGET.dict (to measure what the dictionary brings)",
    )
    parser.add_argument(
        "--own-plateau",
        type=int,
        default=0,
        help="also stop after this many seconds in which perceive's own lines (after inlining) "
        "gained no edge (measured every --own-every seconds; 0: do not measure)",
    )
    parser.add_argument(
        "--own-every",
        type=int,
        default=300,
        help="with --own-plateau: seconds between two measures of perceive's own edges",
    )
    parser.add_argument("libfuzzer", nargs="*", help="further libFuzzer flags (after --)")
    args = parser.parse_args()
    if args.max_seconds <= 0 or args.plateau < 0 or args.own_plateau < 0:
        parser.error("--max-seconds must be positive, --plateau and --own-plateau not negative")
    if args.own_every <= 0:
        parser.error("--own-every must be positive")

    fuzz_dir = os.path.dirname(os.path.abspath(__file__))
    limits = [f"-max_total_time={args.max_seconds}", "-print_final_stats=1", *args.libfuzzer]
    # the format's words (fuzz/dictionary.py), unless the caller names a dictionary
    words = os.path.join(fuzz_dir, "dict", f"{args.target}.dict")
    if (
        not args.no_dictionary
        and os.path.isfile(words)
        and not any(a.startswith("-dict=") for a in args.libfuzzer)
    ):
        limits.append(f"-dict={words}")
    # the corpus that earlier runs grew, kept minimized in the repository (fuzz/grown.py)
    corpus = os.path.join(fuzz_dir, args.corpus)  # an absolute path stays as it is
    seeds = [os.path.join(fuzz_dir, args.seeds)]
    if os.path.isdir(os.path.join(fuzz_dir, "grown", args.target)):
        seeds.append(os.path.join(fuzz_dir, "grown", args.target))
    if args.binary:
        artifacts = os.path.join(fuzz_dir, "artifacts", args.target) + os.sep
        os.makedirs(artifacts, exist_ok=True)
        command = [
            os.path.abspath(args.binary), f"-artifact_prefix={artifacts}", *limits,
            corpus, *seeds,
        ]
    else:
        command = [
            "cargo", "+nightly", "fuzz", "run", "-O", args.target, corpus, *seeds, "--",
            *limits,
        ]
    started = time.monotonic()
    run_began = time.time() - 1  # inputs the run adds to the working corpus are newer
    fuzzing_since = None  # when libFuzzer finished loading the corpus (INITED)
    last_new_edge = None
    last = None  # the newest status line's figures
    edges_at_start = None  # once the corpus is loaded
    executed = None
    stopped_on_plateau = own_plateau = False
    process = subprocess.Popen(
        command,
        cwd=os.path.dirname(fuzz_dir),
        stderr=subprocess.PIPE,
        stdout=subprocess.DEVNULL,
        text=True,
        errors="replace",
        start_new_session=True,
    )
    # A thread reads libFuzzer's lines; the plateau is checked every second, since libFuzzer's
    # `pulse` lines grow rare as the executions grow.
    lines = queue.Queue()

    def read_lines():
        for line in process.stderr:
            lines.put(line)

    reader = threading.Thread(target=read_lines, daemon=True)
    reader.start()
    own = OwnEdges(args, command[0] if args.binary else None, corpus, seeds, run_began)
    while reader.is_alive() or not lines.empty():
        try:
            line = lines.get(timeout=1.0)
        except queue.Empty:
            line = ""
        sys.stderr.write(line)
        now = time.monotonic()
        status = STATUS.match(line)
        if status:
            execs, kind, cov, ft, files, size = status.groups()
            figures = {
                "executions": int(execs),
                "edges": int(cov),
                "features": int(ft),
                "corpus_files": int(files),
                "corpus_size": size,
            }
            if kind == "INITED":
                edges_at_start = figures["edges"]
                fuzzing_since = now
                last_new_edge = now
                if args.own_plateau:
                    own.start()  # from here: the corpus's loading is no fuzzing time
            elif last is not None and figures["edges"] > last["edges"]:
                last_new_edge = now
            last = figures
        found = EXECUTED.search(line)
        if found:
            executed = int(found.group(1))
        if (
            args.plateau
            and last_new_edge is not None
            and not stopped_on_plateau
            and now - last_new_edge >= args.plateau
        ):
            stopped_on_plateau = True
            os.killpg(process.pid, signal.SIGINT)
        if own.failed and not stopped_on_plateau:
            stopped_on_plateau = True  # the record says why
            os.killpg(process.pid, signal.SIGINT)
        if (
            args.own_plateau
            and not stopped_on_plateau
            and own.stalled_for() >= args.own_plateau
        ):
            stopped_on_plateau = own_plateau = True
            os.killpg(process.pid, signal.SIGINT)
    code = process.wait()
    finished = time.monotonic()
    own.stop()  # its last measure is no fuzzing time
    elapsed = finished - started
    if own.failed:
        ended = f"the measure of perceive's own edges failed: {own.failed}"
    elif own_plateau:
        ended = f"no new edge of perceive's own lines in the last {args.own_plateau} s"
    elif stopped_on_plateau:
        ended = f"no new edge in the last {args.plateau} s"
    elif code == 0:
        ended = f"time cap ({args.max_seconds} s)"
    else:
        ended = f"libFuzzer exited with status {code}"
    record = {
        "target": args.target,
        "seconds": round(elapsed),
        "fuzzing_seconds": round(finished - fuzzing_since) if fuzzing_since else 0,
        "seconds_since_new_edge": round(finished - last_new_edge)
        if last_new_edge
        else None,
        "ended": ended,
        "dictionary": any(a.startswith("-dict=") for a in limits),
        "grown": len(seeds) > 1,
        "edges_at_start": edges_at_start,
        **(last or {}),
    }
    if executed is not None:
        record["executions"] = executed
    if own.measures:
        # (seconds of fuzzing, perceive's covered edges, those of its own lines after inlining
        # gained since the first measure) of each measure
        record["own_edges"] = own.measures[-1][1]
        record["own_lines_edges_gained"] = own.measures[-1][2]
        record["own_edges_measured"] = [
            [round(t - fuzzing_since), e, g] for t, e, g in own.measures]
    summary = json.dumps(record)
    print(summary)
    if args.log:
        with open(args.log, "a", encoding="utf-8") as log:
            log.write(summary + "\n")
    # An interrupt we sent is a finished run; anything else non-zero is a finding.
    if own.failed:
        return 1
    if stopped_on_plateau:
        return 0
    return code


class OwnEdges(threading.Thread):
    """Measures perceive's own covered edges every --own-every seconds (see the module doc)."""

    def __init__(self, args, binary, corpus, seeds, run_began):
        super().__init__(daemon=True)
        self.binary = binary or os.path.join(FUZZ_BINARY, args.target)
        self.every = args.own_every
        self.corpus, self.seeds, self.run_began = corpus, seeds, run_began
        # (monotonic time of the corpus snapshot, own covered edges, edges of perceive's own
        # lines after inlining gained since the first measure)
        self.measures = []
        self.first_functions = None  # the first measure's functions, which the gains count from
        self.failed = None
        self.halt = threading.Event()
        self.scratch = None  # made by the first measure: most runs measure nothing

    def inputs(self):
        files = [os.path.join(d, f) for d in self.seeds for f in sorted(os.listdir(d))]
        for name in sorted(os.listdir(self.corpus)):
            path = os.path.join(self.corpus, name)
            try:
                if os.path.getmtime(path) >= self.run_began:
                    files.append(path)
            except FileNotFoundError:
                pass  # replaced by a smaller input meanwhile
        return files

    def run(self):
        if self.measure():  # the seeds alone, where the run starts from
            while not self.halt.wait(self.every) and self.measure():
                pass

    def measure(self):
        """One measure of the seeds and the run's inputs so far; False once one failed."""
        snapshot = time.monotonic()
        if self.scratch is None:
            self.scratch = tempfile.TemporaryDirectory(prefix="plateau-own-")
        try:
            _, _, (covered, _), _, _, functions = measure_edges(
                self.binary, self.inputs(), self.scratch.name)
        except SystemExit as failure:  # own_coverage's message for a failed run
            self.failed = str(failure.code).splitlines()[0]
            return False
        except OSError as failure:  # a corpus folder that is not there
            self.failed = str(failure)
            return False
        if self.first_functions is None:
            self.first_functions = functions
        gained = sum(own_source_gains(self.first_functions, functions).values())
        self.measures.append((snapshot, covered, gained))
        print(f"plateau.py: perceive's own edges: {covered} (of its own lines after inlining: "
              f"{gained:+d} since the first measure)", file=sys.stderr)
        return True

    def stalled_for(self):
        """Seconds from the first measure that reached the most edges of perceive's own lines so
        far to the last one. (The most, since a measure may find a few edges fewer than the one
        before: the standard library's randomized hashing takes other paths.)"""
        if not self.measures:
            return 0
        most = max(g for _, _, g in self.measures)
        first = next(t for t, _, g in self.measures if g == most)
        return self.measures[-1][0] - first

    def stop(self):
        """Ends the measures, then measures the run's inputs once more (unless one failed)."""
        self.halt.set()
        if self.is_alive():
            self.join()
        if self.measures and not self.failed:
            self.measure()
        if self.scratch is not None:
            self.scratch.cleanup()


if __name__ == "__main__":
    sys.exit(main())
