#!/usr/bin/env python3
"""One logger per process: every product source that includes spdlog is compiled against
spdlog's compiled library (SPDLOG_COMPILED_LIB, which linking spdlog::spdlog defines).

A translation unit that sees only spdlog's headers compiles the header-only spdlog, whose
registry is a second one: its lines bypass the logger init_logging() made, and come out in
spdlog's default format without the process's name. Reads CMake's compile_commands.json.
Usage: check_one_logger.py SOURCE_DIR BUILD_DIR
"""
import json
import pathlib
import sys


def main():
    src = pathlib.Path(sys.argv[1]).resolve()
    commands = json.loads((pathlib.Path(sys.argv[2]) / "compile_commands.json").read_text())
    bad = []
    for entry in commands:
        path = pathlib.Path(entry["file"]).resolve()
        if src not in path.parents or (src / "tests") in path.parents:
            continue
        command = entry.get("command") or " ".join(entry.get("arguments", []))
        if '#include <spdlog/' in path.read_text(errors="replace") and \
                "SPDLOG_COMPILED_LIB" not in command:
            bad.append(str(path.relative_to(src)))
    if bad:
        print("logs through spdlog's header-only registry (link spdlog::spdlog):")
        for b in sorted(bad):
            print("  " + b)
        return 1
    print(f"{len(commands)} translation units: every one that logs uses the process's logger")
    return 0


if __name__ == "__main__":
    sys.exit(main())
