#!/usr/bin/env python3
"""The padface front answers a heavy command's --help and argument errors as
padface-full does (apps/padface/command_spec.h).

Usage: front_parity_test.py PADFACE PADFACE_FULL HEAVY_COMMANDS_INC

For every heavy command and subcommand of the generated table: `--help`, an
unknown option, the command with no arguments, and every option given
without its value; plus excluded pairs. Each command line is run through both
binaries; stdout, stderr and the exit code must be the same. Command lines
the front answers itself must also be answered fast: they may not start
padface-full (checked by running the front with padface-full hidden).
"""
import ast
import os
import shutil
import subprocess
import sys
import tempfile


def read_tables(path):
    commands, options = [], []
    table = commands
    with open(path) as f:
        for line in f:
            line = line.strip()
            if line == "#else":
                table = options
            if not line.startswith("{"):
                continue
            body = line.rstrip(",")
            table.append(ast.literal_eval("(" + body[1:-1] + ",)"))
    return commands, options


def command_paths(commands):
    paths = []
    for parent, name, *_ in commands:
        paths.append((paths[parent] if parent >= 0 else []) + [name])
    return paths


def run(binary, args, argv0=None):
    # argv0: the name the program is called by (the front execs padface-full
    # with its own argv, so padface-full's usage lines name `padface`).
    p = subprocess.run([argv0 or binary] + args, executable=binary, capture_output=True,
                       text=True, timeout=60)
    return p.returncode, p.stdout, p.stderr


def main():
    front, full, inc = sys.argv[1:4]
    commands, options = read_tables(inc)
    paths = command_paths(commands)
    if len(paths) < 10 or len(options) < 100:
        print(f"FAIL: the table {inc} looks truncated: {len(paths)} commands, {len(options)} options")
        return 1

    # A command with a required option or subcommand is an error when bare
    # (others would run: `cameras`, `train`).
    needs_more = {i for i, c in enumerate(commands) if c[5] > 0}
    needs_more |= {o[0] for o in options if o[10]}
    lines = []
    for i, path in enumerate(paths):
        lines.append(path + ["--help"])
        lines.append(path + ["--no-such-option"])
        if i in needs_more:
            lines.append(path)
    for opt in options:
        command, names, _desc, _type, _default, _group, _tmin, tmax, emin = opt[:9]
        first = names.split(",")[0]
        if first.startswith("-") and tmax > 0 and emin > 0:
            lines.append(paths[command] + [first])  # its value missing
        excludes = opt[14]
        for other in filter(None, excludes.split(",")):
            if first.startswith("-") and other.startswith("-") and (tmax == 0 or opt[9] == 0):
                lines.append(paths[command] + [first, other])

    # The front alone (padface-full not beside it): what it answers itself.
    alone = tempfile.mkdtemp()
    try:
        shutil.copy(front, os.path.join(alone, "padface"))
        lone_front = os.path.join(alone, "padface")
        failures, answered = 0, 0
        for args in lines:
            a = run(front, args)
            b = run(full, args, argv0=front)
            if a != b:
                failures += 1
                print(f"DIFFER: padface {' '.join(args)}")
                print(f"  front: rc {a[0]}, stderr {a[2]!r}, stdout {a[1][:300]!r}")
                print(f"  full:  rc {b[0]}, stderr {b[2]!r}, stdout {b[1][:300]!r}")
                continue
            c = run(lone_front, args, argv0=front)
            if c == a:
                answered += 1
            elif args[-1] == "--help" or "--no-such-option" in args:
                failures += 1
                print(f"NOT ANSWERED BY THE FRONT: padface {' '.join(args)}: {c[2]!r}")
    finally:
        shutil.rmtree(alone)
    print(f"{len(lines)} command lines over {len(paths)} heavy commands and {len(options)} options: "
          f"{len(lines) - failures} the same through the front and padface-full, "
          f"{answered} answered by the front alone")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
