"""Flash, RAM and stack of the estimator in a linked test image.

Usage: ``python footprint.py IMAGE.elf IMAGE.map ARM_OUTPUT.txt``

Sums the input sections of the linker map by origin: the firmware library
(``libarso_firmware*.a``: the estimator), the generated design (``arso_design.o``: its
constant matrices) and the rest (start-up and test harness). Flash is code, read-only
data and the load image of ``.data``; RAM is ``.data`` and ``.bss``. The library's flash is
also split into the state-feedback functions (``arso_feedback_*``, ``arso_control_step``
and anything of ``StateFeedback`` kept out of line), which an image that never calls them
does not link, and the rest: the estimator alone. The stack figures are the painted
high-water marks the image printed. Also prints ``arm-none-eabi-size``.
"""

from __future__ import annotations

import collections
import re
import subprocess
import sys

OUTPUT = re.compile(r"^(\.\S+)")
INPUT = re.compile(r"^ (\S+)?\s+0x([0-9a-f]+)\s+0x([0-9a-f]+)\s+(\S+)$")
STACK = re.compile(r"^stack of (\S+).*: (\d+) bytes$", re.MULTILINE)
FEEDBACK = re.compile(r"arso_feedback_|arso_control_step|StateFeedback")


def origin(path: str) -> str:
    if "libarso_firmware" in path:
        return "estimator"
    if "arso_design" in path:
        return "design constants"
    return "harness"


def main(argv: list[str]) -> int:
    image, mapfile, arm_output = argv
    sizes: dict[tuple[str, str], int] = collections.defaultdict(int)
    section = None
    pending = None
    with open(mapfile, encoding="utf-8") as f:
        lines = f.read().split("Linker script and memory map", 1)[-1].splitlines()
    for line in lines:
        out = OUTPUT.match(line)
        if out:
            section = out.group(1)
            continue
        m = INPUT.match(line)
        if m and section in (".text", ".data", ".bss", ".ARM.exidx"):
            who = origin(m.group(4))
            size = int(m.group(3), 16)
            sizes[(who, section)] += size
            name = m.group(1) or pending or ""
            if who == "estimator" and section == ".text" and FEEDBACK.search(name):
                sizes[("state feedback", section)] += size
            pending = None
        elif re.match(r"^ \S+$", line):
            pending = line.strip()
    rows = []
    for who in ("estimator", "design constants", "harness"):
        flash = sizes[(who, ".text")] + sizes[(who, ".data")] + sizes[(who, ".ARM.exidx")]
        ram = sizes[(who, ".data")] + sizes[(who, ".bss")]
        rows.append((who, flash, ram))
        print(f"{who}: flash {flash} B ({flash / 1024:.1f} KB), static RAM {ram} B "
              f"(.data {sizes[(who, '.data')]}, .bss {sizes[(who, '.bss')]})")
    feedback = sizes[("state feedback", ".text")]
    alone = rows[0][1] - feedback
    print(f"estimator alone (without the state-feedback functions, {feedback} B): flash {alone} B "
          f"({alone / 1024:.1f} KB)")
    with open(arm_output, encoding="utf-8") as f:
        stacks = dict(STACK.findall(f.read()))
    est_ram = rows[0][2]
    peak = max((int(v) for v in stacks.values()), default=0)
    print(f"estimator RAM: {est_ram} B static + {peak} B stack at most "
          f"({', '.join(f'{k} {v} B' for k, v in stacks.items())})")
    size = subprocess.run(["arm-none-eabi-size", image], check=True, capture_output=True, text=True).stdout
    print("whole test image (arm-none-eabi-size):", " ".join(size.splitlines()[-1].split()[:4]), "(text data bss dec)")
    if sizes[("estimator", ".data")]:
        print(f"FAIL: the estimator has {sizes[('estimator', '.data')]} B of .data (static storage belongs in .bss)")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
