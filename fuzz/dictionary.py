#!/usr/bin/env python3
"""Writes a libFuzzer dictionary for each fuzz target from its seed corpus: the keys, table
names, tags, attributes and quoted words the formats use, and their syntax.

The readers of settings, suites, parts, URDFs and checkpoint headers accept text with large
grammars (TOML with many optional tables, JSON, XML, the safetensors JSON header). Mutating
bytes alone, libFuzzer reaches a new key or table name only by chance; with the words of the
format in a dictionary (`-dict=`), it inserts them whole and reaches the checks behind them
sooner. `make fuzz` passes `dict/TARGET.dict` to libFuzzer (-dict=) when the file exists.

usage: python3 fuzz/dictionary.py            (re)writes fuzz/dict/*.dict from fuzz/corpus/
       python3 fuzz/dictionary.py --check    fails when a committed dictionary is stale
"""

import argparse
import os
import re
import sys

# The targets whose inputs are text, or carry a text header (safetensors).
TARGETS = [
    "candle_checkpoint",
    "checkpoint",
    "config",
    "sensitivity_part",
    "suite",
    "suite_part",
    "train_config",
    "tune_part",
    "urdf",
]

WORD = r"[A-Za-z_][A-Za-z0-9_.\-]{0,47}"
PATTERNS = [
    re.compile(rf"^[ \t]*({WORD})[ \t]*=", re.M),  # TOML key
    re.compile(rf"^[ \t]*\[\[?[ \t]*({WORD})[ \t]*\]", re.M),  # TOML table name
    re.compile(rf'"({WORD})"[ \t]*:'),  # JSON key
    re.compile(rf"</?({WORD})[\s/>]"),  # XML tag
    re.compile(rf"\s({WORD})="),  # XML attribute
    re.compile(r'"([^"\\\x00-\x1f]{1,32})"'),  # a quoted word: enum values, dtypes, names
]

SYNTAX = {
    "toml": ["[", "]", "[[", "]]", " = ", "\n", "true", "false", "nan", "inf", "-inf", "+inf",
             "1e308", "-0.0", "0x7fffffffffffffff", "[]", "{}", "\"\"", "'''", "\"\"\"", "#"],
    "json": ["{", "}", "[", "]", ":", ",", "null", "true", "false", "1e308", "-1e308",
             "-0.0", "18446744073709551615", "\"\"", "[]", "{}"],
    "xml": ["<?xml version=\"1.0\"?>", "<", ">", "</", "/>", "=\"", "\"", "<!--", "-->",
            "<![CDATA[", "]]>", "&amp;", "&#0;", "xmlns:", "nan", "inf", "-1e308", "1e308"],
}


def kinds(name, data):
    """The syntaxes a seed file is written in (by its name, then by its bytes)."""
    found = set()
    if name.endswith(".toml") or re.search(rb"^\w+\s*=", data, re.M):
        found.add("toml")
    if name.endswith(".json") or name.endswith(".safetensors") or b'{"' in data:
        found.add("json")
    if name.endswith(".urdf") or data.lstrip().startswith(b"<"):
        found.add("xml")
    return found


def escape(token):
    """A libFuzzer dictionary value: printable ASCII, with backslash, quote and others escaped."""
    out = []
    for byte in token.encode("utf-8"):
        if byte in (0x5C, 0x22) or not 0x20 <= byte < 0x7F:
            out.append(f"\\x{byte:02X}")
        else:
            out.append(chr(byte))
    return "".join(out)


def dictionary(corpus):
    """The dictionary text for the seed files in `corpus`, sorted and without repeats."""
    words, syntaxes = set(), set()
    for name in sorted(os.listdir(corpus)):
        path = os.path.join(corpus, name)
        if not os.path.isfile(path):
            continue
        with open(path, "rb") as f:
            data = f.read()
        syntaxes |= kinds(name, data)
        text = data.decode("latin-1")
        for pattern in PATTERNS:
            words.update(m for m in pattern.findall(text) if m.isprintable())
    for syntax in syntaxes:
        words.update(SYNTAX[syntax])
    lines = [f"# {os.path.basename(corpus)}: written by fuzz/dictionary.py from its seed corpus"]
    lines += [f'"{escape(w)}"' for w in sorted(words)]
    return "\n".join(lines) + "\n"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="fail when a dictionary is stale")
    args = parser.parse_args()
    here = os.path.dirname(os.path.abspath(__file__))
    if not args.check:
        os.makedirs(os.path.join(here, "dict"), exist_ok=True)
    stale = []
    for target in TARGETS:
        text = dictionary(os.path.join(here, "corpus", target))
        path = os.path.join(here, "dict", f"{target}.dict")
        if args.check:
            try:
                with open(path, encoding="ascii") as f:
                    if f.read() != text:
                        stale.append(path)
            except OSError:
                stale.append(path)
            continue
        with open(path + ".tmp", "w", encoding="ascii") as f:
            f.write(text)
        os.replace(path + ".tmp", path)
        print(f"{path}: {text.count(chr(10)) - 1} entries")
    if stale:
        sys.exit("stale fuzz dictionaries (run python3 fuzz/dictionary.py): " + ", ".join(stale))


if __name__ == "__main__":
    main()
