"""Fails if a function can reach a panic symbol in a linked ARM image.

Usage: ``python check_panic.py IMAGE.elf FUNCTION [FUNCTION ...]``

Builds the static call graph from ``arm-none-eabi-objdump -d`` (direct branches and calls
``b``, ``bl``, ``cbz``/``cbnz`` and conditional branches to another symbol) and walks it
from each FUNCTION. It fails when a reachable symbol is a panic entry point (``panic``,
``unwind``, ``unwrap_failed``, ``expect_failed``, index or length failures, ``assert_failed``)
and, to stay sound, when a reachable function makes an indirect call (``blx rN``, or
``bx rN`` other than a return), whose target it cannot see.
"""

from __future__ import annotations

import re
import subprocess
import sys

OBJDUMP = "arm-none-eabi-objdump"
PANIC = re.compile(r"panic|unwind|unwrap_failed|expect_failed|index_len_fail|index_order_fail|slice_.*fail"
                   r"|len_mismatch|assert_failed|abort", re.IGNORECASE)
FUNCTION = re.compile(r"^([0-9a-f]+) <(.+)>:$")
INSTRUCTION = re.compile(r"^\s+([0-9a-f]+):\s+(\S+)\s*(.*)$")
TARGET = re.compile(r"<([^>+]+)(?:\+0x[0-9a-f]+)?>")
BRANCH = re.compile(r"^(b|bl|blx|cbz|cbnz|b\.w|b\.n)$|^b(eq|ne|cs|hs|cc|lo|mi|pl|vs|vc|hi|ls|ge|lt|gt|le)(\.w|\.n)?$")


def call_graph(image: str) -> tuple[dict[str, set[str]], dict[str, list[str]]]:
    text = subprocess.run([OBJDUMP, "-d", "-C", "--no-show-raw-insn", image], check=True, capture_output=True,
                          text=True).stdout
    calls: dict[str, set[str]] = {}
    indirect: dict[str, list[str]] = {}
    current = None
    for line in text.splitlines():
        head = FUNCTION.match(line)
        if head:
            current = head.group(2)
            calls.setdefault(current, set())
            continue
        ins = INSTRUCTION.match(line)
        if not ins or current is None:
            continue
        mnemonic, operands = ins.group(2), ins.group(3)
        if BRANCH.match(mnemonic):
            target = TARGET.search(operands)
            if target and target.group(1) != current:
                calls[current].add(target.group(1))
            elif not target and mnemonic.startswith("blx"):
                indirect.setdefault(current, []).append(line.strip())
        elif mnemonic.startswith("bx") and operands.split()[0] != "lr":
            indirect.setdefault(current, []).append(line.strip())
        elif mnemonic in ("mov", "mov.w") and operands.replace(" ", "").startswith("pc,"):
            indirect.setdefault(current, []).append(line.strip())
    return calls, indirect


def main(argv: list[str]) -> int:
    image, roots = argv[0], argv[1:]
    calls, indirect = call_graph(image)
    failed = False
    for root in roots:
        if root not in calls:
            print(f"FAIL: {root} is not in {image}")
            failed = True
            continue
        seen = {root}
        parent: dict[str, str] = {}
        todo = [root]
        while todo:
            fn = todo.pop()
            for callee in sorted(calls.get(fn, ())):
                if callee not in seen:
                    seen.add(callee)
                    parent[callee] = fn
                    todo.append(callee)
        panics = sorted(s for s in seen if PANIC.search(s))
        blind = sorted(s for s in seen if s in indirect)
        for sym in panics:
            path = [sym]
            while path[-1] in parent:
                path.append(parent[path[-1]])
            print(f"FAIL: {root} can reach {sym}: {' <- '.join(path)}")
            failed = True
        for fn in blind:
            print(f"FAIL: {root} reaches an indirect call in {fn}: {indirect[fn][0]}")
            failed = True
        if not panics and not blind:
            print(f"no panic path: {root} reaches {len(seen) - 1} other functions, none of them a panic")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
