#!/usr/bin/env python3
"""Measures how much of perceive's own code a fuzz corpus reaches, apart from its dependencies.

libFuzzer's `cov` counts the edges of everything linked into the target: the TOML, JSON, XML,
image and safetensors parsers as well as the project's readers. Its growth does not say whether
the readers' own checks are still being reached for the first time. This runs a target's
coverage build (`cargo +nightly fuzz coverage -O -s none TARGET`, which it builds when missing)
once over a corpus, merges the profile with llvm-profdata, and reports with llvm-cov the regions
and lines covered in the project's sources (`src/`, `train/src/`, `eval/src/`; not `vendor/`
nor `fuzz/`) and in everything linked. Files that gained regions are listed against the
previous snapshot, and so are the regions gained in each package linked (a registry crate by
its `name-version`, the standard library as `std`), which says where libFuzzer's new edges lie
when the project's own code gains none.

`--before TIME` (repeatable, `YYYY-MM-DD HH:MM:SS`, local time) also measures the corpus as it
was at that time: the files whose modification time is not later. libFuzzer writes each new
input once, named by its hash, so the growth of a working corpus over fuzzing rounds can be
measured after the fact. It removes an input only when it replaces it by a smaller one that
covers the same, so a past snapshot may lack a few inputs, and its coverage is a lower bound of
the coverage then. A fuzzer may be running on the corpus meanwhile.

`--uncovered SOURCE` (repeatable, a path under the repository) lists the lines of that source
that the whole corpus never ran, so what a reader's checks still miss can be read line by line;
`--functions REGEX` limits the listing to the functions whose (mangled) names match (with
--edges: the names libFuzzer prints, demangled).

`--coverage-binary FILE` measures with a coverage build kept elsewhere, such as an older
commit's, so that rounds measured before and after a change of the readers still compare.

`--edges` measures with the fuzzing build itself instead (`cargo +nightly fuzz build -O`, or a
copy given by `--fuzz-binary FILE`), so it needs no coverage build: libFuzzer runs the corpus
once with `-print_coverage=1` and lists the edges it covered in each function with the
function's source, and those edges sum to the very `cov` that libFuzzer reports and that
fuzz/plateau.py watches. So it says, package by package, where a run's new edges lie. It counts
edges, not llvm-cov's regions and lines; `--uncovered` then lists the lines with edges never
run, and how many, from the binary's table of edges (`edge_sources`). A function's edges
count for the source of its definition, which includes the library code inlined into it, so
between two snapshots it also prints the edges gained in perceive's own lines after inlining
(`own_source_gains`: libFuzzer names the source of each uncovered edge by its innermost inlined
frame, and `edge_sources` names every edge of the binary the same way, so the covered edges of
a function not run before are told apart by source too), the count that plateau.py's
--own-plateau watches.

usage: python3 fuzz/own_coverage.py --target config --corpus target/fuzz-corpus/config \\
           [--before "2026-12-15 17:38:56"] [--json FILE] \\
           [--uncovered src/config.rs [--functions 'validate|load']] \\
           [--coverage-binary target/fuzz-coverage-80cd25b/config | --edges [--fuzz-binary F]]
Needs nightly Rust with the llvm-tools component (rustup component add llvm-tools-preview);
--edges needs llvm-symbolizer (Debian's llvm package), which libFuzzer uses too.
"""

import argparse
import collections
import datetime
import functools
import glob
import json
import mmap
import os
import re
import shutil
import struct
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
BINARY = os.path.join(
    HERE, "target/x86_64-unknown-linux-gnu/coverage/x86_64-unknown-linux-gnu/release"
)
FUZZ_BINARY = os.path.join(HERE, "target/x86_64-unknown-linux-gnu/release")
# libFuzzer's -print_coverage=1: one line per instrumented function, its source last
FUNCTION_EDGES = re.compile(
    r"^(UN)?COVERED_FUNC: hits: \d+ edges: (\d+)/(\d+) (.*) (\S+?)(?::\d+)?$"
)
# and under each function it ran, one line per edge it did not, named by the source of that
# edge's code after inlining
UNCOVERED_EDGE = re.compile(r"^\s+UNCOVERED_PC: (\S+?)(?::(\d+))?(?::\d+)*$")
# the standard library is under /rustc/HASH/ and its own dependencies under /rust/deps/
STD = r"/rustc/|^/rust/|/\.rustup/"
NOT_OURS = rf"(/\.cargo/|{STD}|/vendor/|/fuzz/)"


def llvm_tool(name):
    sysroot = subprocess.run(
        ["rustc", "+nightly", "--print", "sysroot"], check=True, capture_output=True, text=True
    ).stdout.strip()
    found = glob.glob(os.path.join(sysroot, "lib/rustlib/*/bin", name))
    if not found:
        sys.exit(f"{name} not found under {sysroot}: rustup component add llvm-tools-preview")
    return found[0]


def report_totals(lines):
    """Per-file and total (covered regions, regions, covered lines, lines) of llvm-cov report."""
    per_file, total = {}, None
    for line in lines.splitlines():
        cols = line.split()
        if len(cols) < 10 or not re.fullmatch(r"\d+", cols[1]):
            continue
        regions, missed = int(cols[1]), int(cols[2])
        lines_, missed_lines = int(cols[7]), int(cols[8])
        row = (regions - missed, regions, lines_ - missed_lines, lines_)
        if cols[0] == "TOTAL":
            total = row
        else:
            per_file[cols[0]] = row
    if total is None:
        sys.exit("llvm-cov report gave no TOTAL row")
    return per_file, total


def linked_inputs(corpus_files, work):
    """A scratch folder holding the corpus files (hard links where it can), and their count."""
    inputs = os.path.join(work, "inputs")
    shutil.rmtree(inputs, ignore_errors=True)
    os.makedirs(inputs)
    ran = 0
    for index, path in enumerate(corpus_files):
        # a name of its own for each: two corpora often hold an input under the same name (its
        # SHA-1), and a copy onto the link already there would write through to the corpus
        name = os.path.join(inputs, f"{index:07d}-{os.path.basename(path)}")
        try:
            os.link(path, name)
        except FileNotFoundError:
            continue  # replaced by a smaller input meanwhile, by a fuzzer running on the corpus
        except OSError:  # another file system
            shutil.copy(path, name)
        ran += 1
    return inputs, ran


def run_once(binary, inputs, work, *flags, env=None):
    """libFuzzer's run of every input once, from the repository root as plateau.py runs it."""
    run = subprocess.run(
        [binary, "-runs=0", *flags, "-rss_limit_mb=4096", "-timeout=30",
         f"-artifact_prefix={work}/", inputs],
        env=env, capture_output=True, text=True, cwd=os.path.dirname(HERE),
    )
    if run.returncode != 0:
        sys.exit(f"{binary}: the binary failed on the corpus (rc {run.returncode}):\n"
                 + run.stderr[-2000:])
    return run.stderr


def measure(binary, corpus_files, work):
    raw = os.path.join(work, "raw")
    shutil.rmtree(raw, ignore_errors=True)
    os.makedirs(raw)
    inputs, ran = linked_inputs(corpus_files, work)
    run_once(binary, inputs, work,
             env=dict(os.environ, LLVM_PROFILE_FILE=os.path.join(raw, "%p-%m.profraw")))
    profdata = os.path.join(work, "merged.profdata")
    subprocess.run([llvm_tool("llvm-profdata"), "merge", "-sparse", *glob.glob(raw + "/*"),
                    "-o", profdata], check=True)
    cov = llvm_tool("llvm-cov")

    def report(*extra):
        return subprocess.run([cov, "report", binary, f"-instr-profile={profdata}", *extra],
                              check=True, capture_output=True, text=True).stdout

    ours, ours_total = report_totals(report(f"-ignore-filename-regex={NOT_OURS}"))
    everything, all_total = report_totals(report())
    return ran, ours, ours_total, all_total, by_crate(everything)


def measure_edges(binary, corpus_files, work):
    """As `measure`, in libFuzzer's edges of the fuzzing build: (covered, edges) per source,
    and last the functions as `function_coverage` reads them (for `own_source_gains`)."""
    inputs, ran = linked_inputs(corpus_files, work)
    per_file = {}
    functions = function_coverage(run_once(binary, inputs, work, "-print_coverage=1"),
                                  edge_sources(binary), binary)
    for _, source, covered, edges, _, _ in functions:
        had_covered, had_edges = per_file.get(source, (0, 0))
        per_file[source] = (had_covered + covered, had_edges + edges)
    if not per_file:
        sys.exit(f"{binary}: printed no coverage (-print_coverage=1); is it a libFuzzer build?")
    ours = {name: row for name, row in per_file.items() if not re.search(NOT_OURS, name)}

    def total(rows):
        return tuple(sum(column) for column in zip(*rows)) if rows else (0, 0)

    return (ran, ours, total(ours.values()), total(per_file.values()), by_crate(per_file),
            functions)


def function_coverage(printed, sources, binary):
    """libFuzzer's -print_coverage=1 output, one row per instrumented function in the binary's
    order: (name, source of its definition, covered edges, edges, a Counter of the sources of
    its covered edges, a Counter of the (source, line) of its uncovered edges). libFuzzer lists
    only the uncovered edges, and only of the functions it ran, each named by its source after
    inlining (the innermost inlined frame, which tells the standard library's and the parsers'
    code that the optimizer inlined into a function of perceive's from perceive's own lines);
    the covered ones are the rest of the function's edges in `sources` (`edge_sources`), so they
    are named the same way whether or not the function ran before."""
    functions = []
    for line in printed.splitlines():
        match = FUNCTION_EDGES.match(line)
        if match:
            functions.append((match.group(4), match.group(5), int(match.group(2)),
                              int(match.group(3)), collections.Counter()))
            continue
        match = UNCOVERED_EDGE.match(line)
        if match and functions:
            functions[-1][4][(match.group(1), int(match.group(2) or 0))] += 1
    if len(functions) != len(sources):
        sys.exit(f"{binary}: libFuzzer printed {len(functions)} functions, its table of edges "
                 f"holds {len(sources)}")
    rows = []
    for (name, source, covered, edges, missed), lines in zip(functions, sources):
        every = collections.Counter(where for where, _ in lines)
        missed_sources = collections.Counter()
        for (where, _), count in missed.items():
            missed_sources[where] += count
        if len(lines) != edges or missed_sources - every:
            sys.exit(f"{binary}: {name}: libFuzzer's {edges} edges and their sources disagree "
                     "with the binary's table of edges")
        if covered:
            rows.append((name, source, covered, edges, every - missed_sources, missed))
        else:
            rows.append((name, source, covered, edges, collections.Counter(),
                         collections.Counter(lines)))
    return rows


def edge_sources(binary):
    """`table_edge_sources` of the build now at `binary`, read once per build."""
    status = os.stat(binary)
    return table_edge_sources(os.path.realpath(binary), status.st_size, status.st_mtime_ns)


@functools.lru_cache(maxsize=2)
def table_edge_sources(binary, size, modified):
    """The source and line of each instrumented edge of a fuzzing build, after inlining, as a
    list of (source, line) per function in the binary's order. The sanitizer coverage's PC table
    (`__sancov_pcs`: one (PC, flags) pair per edge, flag 1 where a function begins) is filled in
    at load time by relative relocations, so its PCs are read from `.rela.dyn`; llvm-symbolizer
    names each as libFuzzer names an uncovered edge (the next instruction's innermost inlined
    frame; with the function names asked for, as libFuzzer asks, an edge without line
    information is named by its compilation unit, not ""). About 20 s for a binary of 300,000
    edges; `size` and `modified` (its mtime in ns) only key the cache."""
    with open(binary, "rb") as elf:
        data = mmap.mmap(elf.fileno(), 0, access=mmap.ACCESS_READ)
    if data[:5] != b"\x7fELF\x02":
        sys.exit(f"{binary}: not a 64-bit ELF binary")
    table_at, entry_size, count, names_index = struct.unpack_from("<QxxxxxxxxxxHHH", data, 0x28)
    headers = [struct.unpack_from("<IIQQQQ", data, table_at + i * entry_size)
               for i in range(count)]
    names_at = headers[names_index][4]
    sections = {data[names_at + name:data.find(b"\0", names_at + name)].decode(): header
                for name, *header in headers}
    if "__sancov_pcs" not in sections or ".rela.dyn" not in sections:
        sys.exit(f"{binary}: no __sancov_pcs or .rela.dyn section; is it a libFuzzer build?")
    _, _, table, _, size = sections["__sancov_pcs"]
    _, _, _, relocations_at, relocations_size = sections[".rela.dyn"]
    pcs = [None] * (size // 16)
    for place, _, addend in struct.iter_unpack(
            "<QQq", data[relocations_at:relocations_at + relocations_size]):
        if table <= place < table + size and (place - table) % 16 == 0:
            pcs[(place - table) // 16] = addend
    if None in pcs:
        sys.exit(f"{binary}: {pcs.count(None)} of the {len(pcs)} PCs of __sancov_pcs have no "
                 "relocation; is it a position-independent build?")
    table_offset = sections["__sancov_pcs"][3]
    begins = [struct.unpack_from("<Q", data, table_offset + 16 * i + 8)[0] & 1
              for i in range(len(pcs))]
    data.close()
    symbolizer = shutil.which("llvm-symbolizer")
    if symbolizer is None:
        sys.exit("llvm-symbolizer not found on PATH: apt-get install llvm (make fuzz does)")
    with tempfile.TemporaryFile("w+") as addresses:
        addresses.writelines(f"0x{pc + 1:x}\n" for pc in pcs)
        addresses.seek(0)
        with subprocess.Popen([symbolizer, "--output-style=JSON", "--no-demangle",
                               f"--obj={binary}"], stdin=addresses, stdout=subprocess.PIPE,
                              text=True) as run:
            named = [(frame["FileName"], frame["Line"])
                     for frame in (json.loads(line)["Symbol"][0] for line in run.stdout)]
    if run.returncode != 0 or len(named) != len(pcs):
        sys.exit(f"{binary}: llvm-symbolizer named {len(named)} of {len(pcs)} edges "
                 f"(rc {run.returncode})")
    functions = []
    for begins_function, edge in zip(begins, named):
        if begins_function or not functions:
            functions.append([])
        functions[-1].append(edge)
    return functions


def own_source_gains(before, after):
    """The edges that `after` covers and `before` does not, per source after inlining, counting
    only perceive's own sources: {source: edges}. Both are `function_coverage` rows of one
    binary (so the functions line up), so this is exact: the covered edges of each function are
    named, whether it ran in both or only in `after`."""
    if len(before) != len(after):
        sys.exit("own_source_gains: the two measures come from different binaries")
    gains = collections.Counter()
    for (_, _, _, _, covered_before, _), (_, _, _, _, covered, _) in zip(before, after):
        for where, count in (covered - covered_before).items():
            if not re.search(NOT_OURS, where):
                gains[where] += count
    return dict(gains)


def by_crate(per_file):
    """Covered regions summed per package: a registry crate by its `name-version` folder, the
    standard library as `std`, the project's own sources as `perceive`."""
    summed = {}
    for name, row in per_file.items():
        match = re.search(r"/registry/src/[^/]+/([^/]+)/", name)
        if match:
            package = match.group(1)
        elif re.search(STD, name):
            package = "std"
        elif "/vendor/" in name:
            package = "vendor/" + name.split("/vendor/", 1)[1].split("/", 1)[0]
        elif "/fuzz/" in name:
            package = "fuzz"
        else:
            package = "perceive"
        summed[package] = summed.get(package, 0) + row[0]
    return summed


def uncovered_lines(binary, work, sources, functions):
    """(source, line number, text) of each line the last measured corpus never ran."""
    extra = [f"-name-regex={functions}"] if functions else []
    found = []
    for source in sources:  # one at a time: with -name-regex, llvm-cov heads by function
        shown = subprocess.run(
            [llvm_tool("llvm-cov"), "show", binary,
             f"-instr-profile={os.path.join(work, 'merged.profdata')}", *extra, source],
            check=True, capture_output=True, text=True,
        ).stdout
        for line in shown.splitlines():
            match = re.match(r"\s*(\d+)\|\s*0\|(.*)$", line)
            if match:
                found.append((os.path.relpath(source, os.path.dirname(HERE)),
                              int(match.group(1)), match.group(2)))
    return sorted(set(found))


def uncovered_edges(functions, sources, names):
    """(source, line number, uncovered edges, text) of each line of `sources` (absolute paths)
    with an edge that the last measured corpus never ran, from `function_coverage` rows:
    libFuzzer's uncovered edges in the functions it ran, and every edge of the others, each
    line as the innermost inlined frame names it. `names`: only functions whose names (as
    libFuzzer prints them, demangled) match this regular expression."""
    wanted = {os.path.realpath(source): source for source in sources}
    asked = {}  # each edge's source, resolved once: the source of `sources` it is, or None
    per_line = collections.Counter()
    for name, _, _, _, _, uncovered in functions:
        if names and not re.search(names, name):
            continue
        for (where, number), count in uncovered.items():
            if where not in asked:
                asked[where] = wanted.get(os.path.realpath(where))
            if asked[where]:
                per_line[(asked[where], number)] += count
    found = []
    texts = {}
    for (source, number), count in sorted(per_line.items()):
        if source not in texts:
            with open(source, encoding="utf-8", errors="replace") as text:
                texts[source] = text.read().splitlines()
        text = texts[source][number - 1] if 0 < number <= len(texts[source]) else ""
        found.append((os.path.relpath(source, os.path.dirname(HERE)), number, count, text))
    return found


def modified(path):
    """The file's modification time; infinity for a file a running fuzzer removed meanwhile."""
    try:
        return os.path.getmtime(path)
    except FileNotFoundError:
        return float("inf")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--target", required=True, help="cargo-fuzz target name")
    parser.add_argument("--corpus", required=True, action="append",
                        help="corpus directory (repeatable)")
    parser.add_argument("--before", action="append", default=[],
                        help="also measure the corpus as it was at this time (repeatable)")
    parser.add_argument("--json", help="append one JSON line per snapshot here")
    parser.add_argument("--uncovered", action="append", default=[],
                        help="list the lines of this source the corpus never ran (repeatable)")
    parser.add_argument("--functions", help="with --uncovered: only functions matching this")
    parser.add_argument("--coverage-binary",
                        help="a coverage build of the target kept elsewhere (an older commit's, "
                             "so that rounds compare), instead of cargo fuzz coverage's")
    parser.add_argument("--edges", action="store_true",
                        help="measure libFuzzer's edges with the fuzzing build, not a coverage "
                             "build's regions and lines")
    parser.add_argument("--fuzz-binary",
                        help="with --edges: the fuzz build to run (default: cargo fuzz build's)")
    args = parser.parse_args()
    root = os.path.dirname(HERE)
    for source in args.uncovered:
        if not os.path.isfile(os.path.join(root, source)):
            sys.exit(f"--uncovered {source}: no such source file under {root}")
    if args.functions is not None:
        try:
            re.compile(args.functions)
        except re.error as error:
            sys.exit(f"--functions {args.functions!r}: not a regular expression ({error})")

    if args.edges and args.coverage_binary:
        sys.exit("--edges measures with the fuzzing build: it takes no --coverage-binary")
    if args.fuzz_binary and not args.edges:
        sys.exit("--fuzz-binary goes with --edges")
    if args.edges:
        binary = args.fuzz_binary or os.path.join(FUZZ_BINARY, args.target)
        if not os.path.isfile(binary):
            sys.exit(f"{binary}: no fuzz build of {args.target} "
                     f"(cd fuzz && cargo +nightly fuzz build -O {args.target})")
    else:
        binary = args.coverage_binary or os.path.join(BINARY, args.target)
    if args.coverage_binary and not os.path.isfile(binary):
        sys.exit(f"--coverage-binary {binary}: no such file")
    binary = os.path.abspath(binary)  # it runs from the repository root
    if not args.edges and not os.path.exists(binary):
        subprocess.run(["cargo", "+nightly", "fuzz", "coverage", "-O", "-s", "none",
                        args.target, os.path.join(HERE, "corpus", args.target)],
                       cwd=HERE, check=True)
    files = []
    for corpus in args.corpus:
        if not os.path.isdir(corpus):
            sys.exit(f"{corpus}: not a corpus directory")
        files += [os.path.join(corpus, f) for f in sorted(os.listdir(corpus))]
    snapshots = []
    for when in sorted(args.before):
        try:
            stamp = datetime.datetime.strptime(when, "%Y-%m-%d %H:%M:%S").timestamp()
        except ValueError:
            sys.exit(f"--before {when!r}: want YYYY-MM-DD HH:MM:SS")
        snapshots.append((when, [f for f in files if modified(f) <= stamp]))
    snapshots.append(("now", files))

    unit = "edges" if args.edges else "regions"
    previous, previous_packages, previous_functions = None, None, None
    with tempfile.TemporaryDirectory(prefix="own-coverage-") as work:
        for when, chosen in snapshots:
            if args.edges:
                ran, ours, own, linked, packages, functions = measure_edges(binary, chosen, work)
                print(f"{args.target} {when}: {ran} inputs; perceive's code: {own[0]}/{own[1]} "
                      f"edges; everything linked: {linked[0]}/{linked[1]} edges")
                totals = {"own_edges": list(own), "all_edges": list(linked)}
            else:
                ran, ours, (rc, r, lc, l), (arc, ar, alc, al), packages = measure(
                    binary, chosen, work)
                print(f"{args.target} {when}: {ran} inputs; perceive's code: {rc}/{r} "
                      f"regions, {lc}/{l} lines; everything linked: {arc}/{ar} regions, "
                      f"{alc}/{al} lines")
                totals = {"own_regions": [rc, r], "own_lines": [lc, l],
                          "all_regions": [arc, ar], "all_lines": [alc, al]}
                functions = None
            if previous is not None:
                if args.edges:
                    own_gains = own_source_gains(previous_functions, functions)
                    totals["own_source_edges_gained"] = own_gains
                    print(f"    perceive's own sources, after inlining: "
                          f"{sum(own_gains.values()):+d} edges"
                          + "".join(f"; {name} {count:+d}"
                                    for name, count in sorted(own_gains.items())))
                for name, row in sorted(ours.items()):
                    gained = row[0] - previous.get(name, (0,))[0]
                    if gained:
                        print(f"    {name}: {gained:+d} {unit}")
                gains = {name: covered - previous_packages.get(name, 0)
                         for name, covered in packages.items()}
                gains = sorted((g, name) for name, g in gains.items() if g)
                if gains:
                    print(f"    everything linked, {unit} gained by package: "
                          + ", ".join(f"{name} {g:+d}" for g, name in reversed(gains)))
            previous, previous_packages, previous_functions = ours, packages, functions
            if args.json:
                with open(args.json, "a") as log:
                    log.write(json.dumps({
                        "target": args.target, "corpus_at": when, "inputs": ran, **totals,
                        f"covered_{unit}_by_package": packages,
                    }) + "\n")
        if args.uncovered:
            sources = [os.path.join(root, source) for source in args.uncovered]
            matching = f" (functions matching {args.functions!r})" if args.functions else ""
            if args.edges:
                lines = uncovered_edges(functions, sources, args.functions)
                print(f"{len(lines)} lines with edges never run in {', '.join(args.uncovered)}"
                      f"{matching}, {sum(count for _, _, count, _ in lines)} edges")
                for source, number, count, text in lines:
                    print(f"    {source}:{number}: {count} {text}")
            else:
                lines = uncovered_lines(binary, work, sources, args.functions)
                print(f"{len(lines)} lines never run in {', '.join(args.uncovered)}{matching}")
                for source, number, text in lines:
                    print(f"    {source}:{number}:{text}")


if __name__ == "__main__":
    main()
