#!/usr/bin/env python3
"""Keeps the corpora that libFuzzer grew, minimized, in the repository (fuzz/grown/NAME/), so that
a later run on another machine goes on from them instead of from the seeds again, and so that
`make test`'s smoke replays every one of them.

    python3 fuzz/grown.py pack TARGET --binary BIN --corpus DIR   # minimize DIR into fuzz/grown/TARGET
    python3 fuzz/grown.py check                                   # every kept input is well named

`pack` keeps every input fuzz/grown/TARGET holds and adds those of DIR that reach a feature
they do not: the fuzz binary's set-cover merge (`-set_cover_merge=1`) into a copy of the folder
beside it (.TARGET.partial), whose inputs libFuzzer counts as merged already. Each input is named by
the SHA-1 of its bytes, as libFuzzer names them. So a round only adds files, and the repository's
history holds each kept input once. fuzz/plateau.py (so `make fuzz`) gives fuzz/grown/TARGET to libFuzzer as a second seed
directory.
`check` (run by `make test`) fails on a folder that is not a fuzz target's or a file whose name
is not the SHA-1 of its bytes.
"""

import argparse
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile

FUZZ_DIR = os.path.dirname(os.path.abspath(__file__))
GROWN_DIR = os.path.join(FUZZ_DIR, "grown")


def files_of(directory):
    return [
        os.path.join(directory, name)
        for name in sorted(os.listdir(directory))
        if os.path.isfile(os.path.join(directory, name))
    ]


def sha1_of(path):
    with open(path, "rb") as f:
        return hashlib.sha1(f.read()).hexdigest()


def pack(args):
    if not os.path.isdir(args.corpus) or not files_of(args.corpus):
        sys.exit(f"error: the corpus {args.corpus} is missing or empty")
    kept_before = os.path.join(GROWN_DIR, args.target)
    set_aside = os.path.join(GROWN_DIR, f".{args.target}.old")
    if os.path.isdir(set_aside) and not os.path.isdir(kept_before):
        # a pack that stopped between its two renames (below): the old inputs go back first
        os.replace(set_aside, kept_before)
    shutil.rmtree(set_aside, ignore_errors=True)
    # the new folder is built beside the old one, complete before it takes the old one's place,
    # and the old one is moved aside, not removed, until it has: each step is one rename, so a
    # stop at any point leaves the old inputs or the new ones under fuzz/grown/TARGET, or the old
    # ones in .TARGET.old, which the next pack puts back
    staged = os.path.join(GROWN_DIR, f".{args.target}.partial")
    shutil.rmtree(staged, ignore_errors=True)
    os.makedirs(staged)
    before = files_of(kept_before) if os.path.isdir(kept_before) else []
    for path in before:
        shutil.copyfile(path, os.path.join(staged, os.path.basename(path)))
    with tempfile.TemporaryDirectory(prefix=f"grown-{args.target}-") as scratch:
        command = [
            os.path.abspath(args.binary), "-set_cover_merge=1", "-rss_limit_mb=2048",
            "-malloc_limit_mb=1100", "-timeout=10", f"-artifact_prefix={scratch}/",
            staged, os.path.abspath(args.corpus),
        ]
        # from the repository root, as plateau.py and make test's smoke run the harnesses
        merged = subprocess.run(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                cwd=os.path.dirname(FUZZ_DIR))
    lost = {os.path.basename(p) for p in before} - set(os.listdir(staged))
    if merged.returncode != 0 or not files_of(staged) or lost:
        shutil.rmtree(staged)
        tail = merged.stderr.decode(errors="replace").splitlines()[-5:]
        sys.exit(
            f"error: the merge of {args.corpus} failed (exit {merged.returncode}), kept nothing "
            f"or dropped {len(lost)} of the inputs kept before; {kept_before} is left as it "
            f"was:\n" + "\n".join(tail)
        )
    total = 0
    for path in files_of(staged):  # libFuzzer names what it adds by its SHA-1; make sure
        name = sha1_of(path)
        if os.path.basename(path) != name:
            os.replace(path, os.path.join(staged, name))
        total += os.path.getsize(os.path.join(staged, name))
    kept_count = len(files_of(staged))
    if os.path.isdir(kept_before):
        os.replace(kept_before, set_aside)
    os.replace(staged, kept_before)
    shutil.rmtree(set_aside, ignore_errors=True)
    print(
        f"{args.target}: {len(files_of(args.corpus))} inputs -> {kept_count} kept "
        f"({kept_count - len(before)} added, {total} bytes) in {os.path.relpath(kept_before)}"
    )


def check(_args):
    failures = []
    counted = []
    if os.path.isdir(GROWN_DIR):
        for target in sorted(os.listdir(GROWN_DIR)):
            folder = os.path.join(GROWN_DIR, target)
            if target.startswith(".") and target.endswith((".old", ".partial")):
                failures.append(f"{folder}: left by a pack that stopped part-way; run the pack "
                                f"again (it puts .old back) or remove the folder")
                continue
            if not os.path.isfile(os.path.join(FUZZ_DIR, "fuzz_targets", f"{target}.rs")):
                failures.append(f"{folder}: not the folder of a fuzz target")
                continue
            names = sorted(os.listdir(folder))
            for name in names:
                path = os.path.join(folder, name)
                if not os.path.isfile(path) or sha1_of(path) != name:
                    failures.append(f"{path}: not an input named by the SHA-1 of its bytes")
            counted.append(f"{target} {len(names)}")
    if failures:
        sys.exit("error: " + "\n".join(failures))
    print("grown corpora: " + (", ".join(counted) or "none"))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True)
    packing = commands.add_parser("pack", help="minimize a working corpus into fuzz/grown/")
    packing.add_argument("target")
    packing.add_argument("--binary", required=True, help="the target's built fuzz binary")
    packing.add_argument("--corpus", required=True, help="the working corpus to minimize")
    packing.set_defaults(run=pack)
    checking = commands.add_parser("check", help="every input in fuzz/grown/ is well named")
    checking.set_defaults(run=check)
    args = parser.parse_args()
    args.run(args)


if __name__ == "__main__":
    main()
