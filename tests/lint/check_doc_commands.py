#!/usr/bin/env python3
"""Every command example in the README, docs/*.md and the `ahrs SUBCOMMAND --help` footers, checked.

  check_doc_commands.py --root SRC --ahrs AHRS --board-sim SIM

The examples are the lines of the fenced code blocks (``` with no language, sh, bash, console or
shell), backslash continuations joined, `$ ` prompts and `# comments` removed, split at `&&`, `;`,
`|` and a trailing `&`. Each command is checked as far as it can be without the hardware it names:

- `ahrs ...` and `ahrs-board-sim ...` (under any path): run with AHRS_CHECK_ARGS=1, which parses
  and checks the whole command line (flags, types, ranges, choices, required options, input files
  that must exist) and runs nothing. Files the example names are created empty in a scratch
  directory first (absolute ones are moved there). A synopsis is expanded: `[--x V]` is checked
  with and without, `a|b` takes each alternative, a placeholder (NAME, HZ, FILE, ...) a value.
- `scripts/X`, `./scripts/X`, `tests/.../run-in-uml`, `packaging/...`: the file exists and is
  executable (and the command after `run-in-uml --` is checked in turn).
- `cmake --preset P`, `cmake --build --preset P [--target T...]`, `ctest --preset P`: the preset
  exists in CMakePresets.json, each target is defined in a CMakeLists.txt.
- `cd DIR`: DIR is one of the build trees of a preset.

Anything else (apt, sudo, systemctl, openocd, st-flash, ...) is not ours and is left alone.
Exit 0 when every example passes, 1 with FILE:LINE: COMMAND: WHY for each failure.
"""
import argparse
import itertools
import json
import os
import re
import shlex
import subprocess
import sys
import tempfile
from pathlib import Path

SHELL_LANGS = {"", "sh", "bash", "console", "shell"}
# Placeholders of the synopses in the docs, and a value that stands for them.
PLACEHOLDERS = {
    "NAME": "mekf", "HZ": "200", "S": "10", "N": "1", "FILE": "file.toml", "DEV": "/dev/ttyUSB0",
    "IFACE": "can0", "PORT": "5005", "ADDR": "127.0.0.1", "LOG": "flight.log", "CH": "0",
    "SECONDS": "10", "KEY": "mekf.gyro_noise", "DIR": "out", "HOURS": "1", "INTERVAL_S": "60",
    "OUT.csv": "out.csv", "IN.csv": "in.csv", "FILE.toml": "file.toml", "X.csv": "x.csv",
}
FILE_SUFFIXES = (".toml", ".log", ".candump", ".csv", ".gz", ".txt", ".jsonl", ".png", ".bin")
OURS = {"ahrs", "ahrs-board-sim"}
ALT = "\x1f"  # stands for a synopsis' `|` while a line is lexed


def code_blocks(path):
    """(line number, text) of each line in a shell code block of a Markdown file."""
    in_block = shell = False
    for n, line in enumerate(path.read_text().splitlines(), 1):
        fence = re.match(r"^\s*```\s*([\w+-]*)", line)
        if fence:
            in_block = not in_block
            shell = in_block and fence.group(1).lower() in SHELL_LANGS
            continue
        if shell:
            yield n, line


def logical_lines(lines):
    """Backslash continuations joined; (first line number, text)."""
    held, start = "", 0
    for n, text in lines:
        if not held:
            start = n
        if text.rstrip().endswith("\\"):
            held += text.rstrip()[:-1] + " "
            continue
        yield start, held + text
        held = ""
    if held:
        yield start, held


def split_commands(text):
    """Tokens of each simple command of a line (prompts and comments gone)."""
    text = re.sub(r"^\s*\$\s+", "", text)
    # a|b between words is a synopsis' alternatives, not a pipe: kept through the lexer
    text = re.sub(r"(?<=[\w\]])\|(?=[\w\[-])", ALT, text)
    try:
        lex = shlex.shlex(text, posix=True, punctuation_chars=";&|")
        lex.whitespace_split = True
        lex.commenters = "#"
        tokens = list(lex)
    except ValueError:
        return []
    commands, current = [], []
    for t in tokens:
        if t and set(t) <= set(";&|"):
            if current:
                commands.append(current)
            current = []
        else:
            current.append(t.replace(ALT, "|"))
    if current:
        commands.append(current)
    return commands


def expand(text):
    """The variants of a synopsis: each [optional] part without and with, each a|b alternative."""
    parts = re.split(r"(\[[^\[\]]*\])", text)
    options = [[p] if not (p.startswith("[") and p.endswith("]")) else ["", p[1:-1]]
               for p in parts]
    variants = []
    for combo in itertools.product(*options):
        line = "".join(combo)
        alts = [t.split("|") if "|" in t and not t.startswith("'") else [t]
                for t in line.split(" ")]
        width = max(len(a) for a in alts)
        for i in range(width):
            variants.append(" ".join(a[min(i, len(a) - 1)] for a in alts))
    return list(dict.fromkeys(variants))


def placeholder_free(tokens):
    out = []
    for t in tokens:
        # whole-token placeholders and ones after a path (/dev/pts/N) or in KEY=a,b
        t = PLACEHOLDERS.get(t, t)
        t = re.sub(r"(?<=/)([A-Z][A-Z_]*)$", lambda m: PLACEHOLDERS.get(m.group(1), m.group(1)), t)
        out.append(t)
    return out


class Checker:
    def __init__(self, root, ahrs, board_sim):
        self.root = root
        self.programs = {"ahrs": ahrs, "ahrs-board-sim": board_sim}
        presets = json.loads((root / "CMakePresets.json").read_text())
        self.presets = {k: {p["name"] for p in presets.get(k, [])}
                        for k in ("configurePresets", "buildPresets", "testPresets")}
        self.build_dirs = {f"build/{p}" for p in self.presets["configurePresets"]}
        cmake_text = "\n".join(p.read_text() for p in root.rglob("CMakeLists.txt")
                               if "build" not in p.relative_to(root).parts[:1])
        self.targets = set(re.findall(
            r"(?:add_executable|add_library|add_custom_target|ahrs_add_gtest|ahrs_add_fuzz_target|"
            r"ahrs_add_benchmark|add_fuzz_target|ahrs_add_bench)\(\s*([\w.+-]+)", cmake_text))
        self.targets |= {"all", "install", "flash", "fuzz_all", "package", "clean"}
        self.checked = {"ours": 0, "scripts": 0, "cmake": 0}
        self.verbose = False

    def check(self, tokens):
        """None when the command is fine (or not ours), else why not."""
        while tokens and re.match(r"^[A-Z_]+=", tokens[0]):  # VAR=value prefixes
            tokens = tokens[1:]
        if not tokens:
            return None
        head = tokens[0]
        name = os.path.basename(head)
        if name in OURS:
            return self.check_ours(name, tokens[1:])
        if name == "run-in-uml" or head.startswith(("scripts/", "./scripts/", "packaging/")):
            path = self.root / head.lstrip("./") if head.startswith("./") else self.root / head
            if not (path.is_file() and os.access(path, os.X_OK)):
                return f"{head}: no such executable in the repository"
            self.checked["scripts"] += 1
            if name == "run-in-uml" and "--" in tokens:
                return self.check(tokens[tokens.index("--") + 1:])
            return None
        if name in ("cmake", "ctest"):
            return self.check_cmake(name, tokens[1:])
        if name == "cd" and len(tokens) == 2 and tokens[1].startswith("build/"):
            if tokens[1] not in self.build_dirs:
                return f"cd {tokens[1]}: no preset builds there"
        return None

    def check_cmake(self, name, args):
        self.checked["cmake"] += 1
        kind = "testPresets" if name == "ctest" else (
            "buildPresets" if "--build" in args else "configurePresets")
        for flag, value in zip(args, args[1:]):
            if flag == "--preset" and value not in self.presets[kind]:
                return f"{name}: no {kind[:-7]} preset '{value}'"
            if flag == "--test-dir" and value.split("/")[:2] and "/".join(
                    value.split("/")[:2]) not in self.build_dirs:
                return f"ctest --test-dir {value}: no preset builds there"
        if "--target" in args:
            for t in args[args.index("--target") + 1:]:
                if t.startswith("-"):
                    break
                if t not in self.targets:
                    return f"cmake --target {t}: no such target in any CMakeLists.txt"
        return None

    def check_ours(self, name, args):
        failures = []
        for variant in expand(" ".join(shlex.quote(a) if " " in a else a for a in args)):
            argv = placeholder_free(variant.split())
            with tempfile.TemporaryDirectory() as scratch:
                argv = [self.materialise(a, Path(scratch)) for a in argv]
                r = subprocess.run([self.programs[name], *argv], cwd=scratch, env=dict(
                    os.environ, AHRS_CHECK_ARGS="1"), capture_output=True, text=True, timeout=30)
            self.checked["ours"] += 1
            if self.verbose:
                print(f"  {'ok ' if r.returncode == 0 else 'BAD'} {name} {' '.join(argv)}")
            if r.returncode != 0:
                why = (r.stderr.strip() or r.stdout.strip()).splitlines()
                failures.append(f"`{name} {' '.join(argv)}` exit {r.returncode}: "
                                f"{why[0] if why else ''}")
        return "; ".join(failures) or None

    @staticmethod
    def materialise(arg, scratch):
        """A file the example names: created empty in the scratch directory."""
        value = arg.split("=", 1)[1] if arg.startswith("--") and "=" in arg else arg
        if arg.startswith("-") and value is arg or not value.endswith(FILE_SUFFIXES):
            return arg
        path = scratch / (Path(value).name if value.startswith("/") else value)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.touch()
        return arg.replace(value, str(path)) if value.startswith("/") else arg


def help_examples(ahrs):
    """(source, command) of each example in the footers of `ahrs SUBCOMMAND --help`."""
    top = subprocess.run([ahrs, "--help"], capture_output=True, text=True).stdout
    subs = re.findall(r"^\s{2}(\w[\w-]*)\s{2,}", top.split("SUBCOMMANDS:")[-1], re.M)
    for sub in subs:
        text = subprocess.run([ahrs, sub, "--help"], capture_output=True, text=True).stdout
        if "Examples:" not in text:
            continue
        for line in text.split("Examples:", 1)[1].splitlines()[1:]:
            if not line.startswith("  ahrs "):
                break
            yield f"ahrs {sub} --help", re.sub(r"\s+\(.*\)\s*$", "", line.strip())


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--root", type=Path, required=True)
    ap.add_argument("--ahrs", required=True)
    ap.add_argument("--board-sim", required=True)
    ap.add_argument("--min-ours", type=int, default=40,
                    help="fail when fewer `ahrs`/`ahrs-board-sim` command lines are found")
    ap.add_argument("--verbose", action="store_true", help="list every command line checked")
    a = ap.parse_args()
    checker = Checker(a.root, a.ahrs, a.board_sim)
    checker.verbose = a.verbose
    failures = []
    docs = [a.root / "README.md", *sorted((a.root / "docs").glob("*.md"))]
    examples = []
    for doc in docs:
        for n, text in logical_lines(code_blocks(doc)):
            examples.extend((f"{doc.relative_to(a.root)}:{n}", c) for c in split_commands(text))
    examples.extend((src, shlex.split(c)) for src, c in help_examples(a.ahrs))
    for where, tokens in examples:
        why = checker.check(tokens)
        if why:
            failures.append(f"{where}: {why}")
    print(f"check_doc_commands: {len(examples)} commands; checked {checker.checked['ours']} "
          f"ahrs/ahrs-board-sim command lines, {checker.checked['scripts']} scripts, "
          f"{checker.checked['cmake']} cmake/ctest; {len(failures)} failed")
    for f in failures:
        print("  " + f)
    if checker.checked["ours"] < a.min_ours:
        print(f"check_doc_commands: only {checker.checked['ours']} command lines of ours found "
              f"(expected at least {a.min_ours}): is the extraction broken?")
        return 1
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
