"""Instructions and estimated cycles per step from two QEMU execution traces.

Usage: ``python trace_count.py IMAGE.elf SHORT.log LONG.log STEPS ARM_OUTPUT.txt``

The traces come from ``-singlestep -d exec,nochain`` (one logged translation block per
executed instruction) of two images that differ only in how many steps they run; the
difference of their per-address counts is what ``STEPS`` extra steps executed. Prints the
instructions per step, checks them against the SysTick figure in ARM_OUTPUT.txt (they
must agree within 1 %), and estimates the cycles per step from that instruction mix with
the Cortex-M4 timings (Cortex-M4 Technical Reference Manual, section 3.3; FPv4-SP
timings, section 7.2.3): zero wait states, every load and store 2 cycles (no pipelining
credit), taken or not every branch 2 and a call or return 3, ``ldm``/``stm``/``push``/
``pop`` and their FP forms 1 + words moved (a double register is two), ``vmla``/``vfma``
3, ``vdiv``/``vsqrt`` 14, other FP and integer data processing 1, divides 12.
"""

from __future__ import annotations

import collections
import re
import subprocess
import sys

INSTRUCTION = re.compile(r"^\s+([0-9a-f]+):\s+(\S+)\s*(.*)$")
TRACE = re.compile(r"^Trace \d+: \S+ \[[0-9a-f]+/([0-9a-f]+)/")
SYSTICK = re.compile(r"instructions per step \(systick[^)]*\): ([0-9.]+)")


def registers(operands: str) -> int:
    group = re.search(r"\{([^}]*)\}", operands)
    if not group:
        return 1
    count = 0
    for part in group.group(1).split(","):
        part = part.strip()
        # A double register is two words, and FPv4-SP moves one word a cycle
        # (VLDM.64 / VPUSH.64: 1 + 2 N).
        width = 2 if part.startswith("d") else 1
        if "-" in part:
            lo, hi = (int(re.sub(r"\D", "", x)) for x in part.split("-"))
            count += (hi - lo + 1) * width
        elif part:
            count += width
    return count


def cycles(mnemonic: str, operands: str) -> int:
    m = mnemonic.split(".")[0]
    if m in ("vmla", "vmls", "vnmla", "vnmls", "vfma", "vfms", "vfnma", "vfnms"):
        return 3
    if m in ("vdiv", "vsqrt"):
        return 14
    if m in ("vldr", "vstr", "ldr", "ldrb", "ldrh", "ldrsb", "ldrsh", "str", "strb", "strh", "ldrd", "strd"):
        return 3 if m in ("ldrd", "strd") else 2
    if m in ("vldmia", "vldmdb", "vstmia", "vstmdb", "vpush", "vpop", "vldm", "vstm", "ldm", "ldmia", "ldmdb",
             "stm", "stmia", "stmdb", "push", "pop"):
        extra = 3 if m == "pop" and "pc" in operands else 0
        return 1 + registers(operands) + extra
    if m in ("bl", "blx") or (m == "bx" and "lr" in operands):
        return 3
    if m.startswith("b") and (m in ("b", "bx") or re.fullmatch(r"b(eq|ne|cs|hs|cc|lo|mi|pl|vs|vc|hi|ls|ge|lt|gt|le)",
                                                                m)):
        return 2
    if m in ("cbz", "cbnz"):
        return 2
    if m in ("udiv", "sdiv"):
        return 12
    if m in ("mla", "mls"):
        return 2
    return 1


def disassembly(image: str) -> dict[int, tuple[str, str]]:
    text = subprocess.run(["arm-none-eabi-objdump", "-d", "--no-show-raw-insn", image], check=True,
                          capture_output=True, text=True).stdout
    out = {}
    for line in text.splitlines():
        ins = INSTRUCTION.match(line)
        if ins:
            out[int(ins.group(1), 16)] = (ins.group(2), ins.group(3))
    return out


def counts(log: str) -> collections.Counter[int]:
    c: collections.Counter[int] = collections.Counter()
    with open(log, encoding="utf-8", errors="replace") as f:
        for line in f:
            m = TRACE.match(line)
            if m:
                c[int(m.group(1), 16)] += 1
    return c


def main(argv: list[str]) -> int:
    image, short, long, steps, arm_output = argv[0], argv[1], argv[2], int(argv[3]), argv[4]
    code = disassembly(image)
    extra = counts(long)
    extra.subtract(counts(short))
    if any(v < 0 for v in extra.values()):
        print("FAIL: the longer run executed an address fewer times than the shorter one")
        return 1
    instructions = sum(extra.values()) / steps
    unknown = [pc for pc in extra if extra[pc] and pc not in code]
    if unknown:
        print(f"FAIL: traced addresses not in the disassembly, e.g. {unknown[0]:#x}")
        return 1
    estimate = sum(n * cycles(*code[pc]) for pc, n in extra.items()) / steps
    mix: collections.Counter[str] = collections.Counter()
    for pc, n in extra.items():
        mix[code[pc][0].split(".")[0]] += n
    top = ", ".join(f"{m} {n / steps:.0f}" for m, n in mix.most_common(6))
    print(f"instructions per step (execution trace, {steps} steps): {instructions:.1f}")
    print(f"instruction mix per step: {top}")
    print(f"estimated cycles per step (Cortex-M4 timings, no wait states): {estimate:.0f}")
    with open(arm_output, encoding="utf-8") as f:
        found = SYSTICK.search(f.read())
    if not found:
        print("FAIL: no SysTick figure in the ARM output")
        return 1
    systick = float(found.group(1))
    if abs(systick - instructions) > 0.01 * instructions:
        print(f"FAIL: SysTick gives {systick} instructions per step, the trace {instructions:.1f}")
        return 1
    print(f"the two methods agree: SysTick {systick}, trace {instructions:.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
