#!/usr/bin/env python3
"""ahrs(1) is in step with the program's own --help.

Runs `ahrs --help` and `ahrs <subcommand> --help` (recursively, for `calibrate`), and checks that
the man page packaging/man/ahrs.1 has a subsection ".SS ahrs <subcommand>" for every subcommand
and none for a subcommand that does not exist, and that the options of each subsection (its .TP
items plus those of the option groups named in its `.\\" options:` comment) are exactly the
options and positionals of that subcommand's --help (less -h/--help/--help-all).

usage: check_man_page.py --ahrs PATH --man packaging/man/ahrs.1
"""
import argparse
import re
import subprocess
import sys

HELP_ONLY = {"-h", "--help", "--help-all"}


def run_help(ahrs, path):
    out = subprocess.run([ahrs, *path, "--help"], capture_output=True, text=True, timeout=60)
    if out.returncode != 0:
        sys.exit(f"`ahrs {' '.join(path)} --help` exited {out.returncode}: {out.stderr}")
    return out.stdout


def help_sections(text):
    """CLI11's help: 'Positionals:', 'Options:', 'Subcommands:' blocks of indented lines."""
    sections, current = {}, None
    for line in text.splitlines():
        head = re.match(r"^(Positionals|Options|Subcommands):$", line)
        if head:
            current = sections.setdefault(head.group(1), [])
        elif not line.strip() or not line.startswith(" "):
            current = None if not line.startswith(" ") else current
        elif current is not None and re.match(r"^  \S", line):
            current.append(line.strip())
    return sections


def help_options(text):
    """Option names (and positional names) that --help lists, -h/--help/--help-all excluded."""
    sections = help_sections(text)
    names = set()
    for line in sections.get("Options", []):
        spec = line.split()[0]  # "-q,--quiet" or "--serial"
        names.update(n for n in spec.split(",") if n.startswith("-"))
    for line in sections.get("Positionals", []):
        names.add(line.split()[0])
    return names - HELP_ONLY


def help_subcommands(text):
    return [line.split()[0] for line in help_sections(text).get("Subcommands", [])]


def unroff(line):
    line = re.sub(r"\\f[BIRP]", "", line)
    line = line.replace("\\-", "-").replace('"', "")
    return re.sub(r"^\.(BI|BR|IR|RB|RI|B|I)\s+", "", line)


def man_item_names(item_line):
    """Names that a .TP item line defines: its options (-q, --quiet), or a positional in caps."""
    text = unroff(item_line)
    names = set(re.findall(r"(?<![\w-])(--?[A-Za-z][\w-]*)", text))
    if not names:
        names = set(re.findall(r"^([A-Z][A-Z0-9_]*)$", text.strip()))
    return names


def parse_man(path):
    """{subcommand path: (own option names, [group names])}, {group: option names}."""
    lines = open(path, encoding="utf-8").read().splitlines()
    commands, groups = {}, {}
    target = None
    for i, line in enumerate(lines):
        ss = re.match(r'^\.SS\s+"?([^"]*)"?$', line)
        if ss:
            title = ss.group(1)
            target = None
            if title.startswith("ahrs "):
                key = tuple(title.split()[1:])
                commands[key] = (set(), [])
                target = commands[key][0]
            continue
        opt = re.match(r'^\.\\" options:(.*)$', line)
        if opt and commands:
            last = list(commands)[-1]
            commands[last][1].extend(opt.group(1).split())
            continue
        grp = re.match(r'^\.\\" group: (\S+)$', line)
        if grp:
            target = groups.setdefault(grp.group(1), set())
            continue
        if line.startswith(".SH"):
            target = None
        if line == ".TP" and target is not None and i + 1 < len(lines):
            target.update(man_item_names(lines[i + 1]))
    return commands, groups


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--ahrs", required=True)
    ap.add_argument("--man", required=True)
    args = ap.parse_args()

    commands, groups = parse_man(args.man)
    errors = []
    program = {}
    todo = [()]
    while todo:
        path = todo.pop()
        text = run_help(args.ahrs, path)
        subs = help_subcommands(text)
        todo.extend(path + (s,) for s in subs)
        if path:
            program[path] = help_options(text)

    for path in sorted(set(program) - set(commands)):
        errors.append(f"ahrs {' '.join(path)}: a subcommand without a '.SS ahrs ...' subsection")
    for path in sorted(set(commands) - set(program)):
        errors.append(f"man page documents 'ahrs {' '.join(path)}', which the program lacks")
    for path in sorted(set(program) & set(commands)):
        own, group_names = commands[path]
        documented = set(own)
        for g in group_names:
            if g not in groups:
                errors.append(f"ahrs {' '.join(path)}: unknown option group '{g}'")
            documented |= groups.get(g, set())
        name = "ahrs " + " ".join(path)
        for o in sorted(program[path] - documented):
            errors.append(f"{name}: {o} is in --help but not in the man page")
        for o in sorted(documented - program[path]):
            errors.append(f"{name}: the man page documents {o}, which --help does not list")

    if errors:
        print("\n".join(errors))
        print(f"man page out of step with --help: {len(errors)} differences")
        return 1
    total = sum(len(v) for v in program.values())
    print(f"man page in step with --help: {len(program)} subcommands, {total} options")
    return 0


if __name__ == "__main__":
    sys.exit(main())
