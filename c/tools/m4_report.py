"""The Cortex-M4F report (make -C c cortex-m4f): code size and worst-case stack of syn_step.

Reads the image with the controller (bench/m4_image.c) and the one without, the library's
-fstack-usage files, and the image's disassembly: each function's frame is what its prologue
reserves (push/stmdb: 4 bytes a register, vpush: 8 a double register, sub sp: the amount;
for the library's own functions, -fstack-usage's figure), and the worst stack of syn_step is
the heaviest path of its call graph (`bl` targets), newlib's libm included; the reachable
worst case leaves out the large-angle reduction the float build never calls. Writes
build/m4/report.json and prints it. Standard library only (python3).
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

M4 = Path(sys.argv[1] if len(sys.argv) > 1 else "build/m4")
PREFIX = sys.argv[2] if len(sys.argv) > 2 else "arm-none-eabi-"
PROLOGUE = 24  # instructions searched for the frame set-up


def text_size(path: Path) -> int:
    out = subprocess.run([PREFIX + "size", str(path)], capture_output=True, text=True,
                         check=True).stdout
    return int(out.splitlines()[-1].split()[0])


def functions(elf: Path) -> dict[str, list[str]]:
    out = subprocess.run([PREFIX + "objdump", "-d", "--no-show-raw-insn", str(elf)],
                         capture_output=True, text=True, check=True).stdout
    body: dict[str, list[str]] = {}
    current = None
    for line in out.splitlines():
        head = re.match(r"^[0-9a-f]+ <([^>]+)>:$", line)
        if head:
            current = head.group(1)
            body[current] = []
        elif current and "\t" in line:
            body[current].append(line.split("\t", 1)[1].strip())
    return body


def frame(instructions: list[str]) -> int:
    total = 0
    for ins in instructions[:PROLOGUE]:
        regs = re.search(r"\{([^}]*)\}", ins)
        if re.match(r"(push|stmdb(\.w)?\s+sp!)", ins) and regs:
            total += 4 * len([r for r in regs.group(1).split(",") if r.strip()])
        elif ins.startswith("vpush") and regs:
            lo, _, hi = regs.group(1).partition("-")
            total += 8 * (int(hi[1:]) - int(lo[1:]) + 1 if hi else 1)
        elif m := re.match(r"sub(\.w)?\s+sp,\s*(sp,\s*)?#(\d+)", ins):
            total += int(m.group(3))
    return total


def main() -> None:
    body = functions(M4 / "image-DWITH_SYN.elf")
    su = {}
    for f in M4.glob("*.su"):
        for line in f.read_text().splitlines():
            name, size, _ = line.rsplit("\t", 2)
            su[name.rsplit(":", 1)[-1]] = int(size)
    frames = {name: su.get(name, frame(ins)) for name, ins in body.items()}
    # calls: bl, and branches to another function's start (tail calls, counted as calls: an
    # over-estimate, since a tail call frees its caller's frame first)
    call = re.compile(r"(bl|b(\.w)?)\s+[0-9a-f]+ <([^>+]+)>$")
    calls = {name: sorted({m.group(3) for ins in ins_list if (m := call.match(ins))} - {name})
             for name, ins_list in body.items()}

    def worst(name: str, seen: tuple = ()) -> tuple[int, list[str]]:
        best = (0, [])
        for callee in calls.get(name, []):
            if callee in seen:
                continue
            best = max(best, worst(callee, (*seen, name)))
        return frames.get(name, 0) + best[0], [name, *best[1]]

    stack, path = worst("syn_step")
    # newlib's sinf/cosf reach __kernel_rem_pio2f only for |angle| >= 2^7 pi/2 (~201 rad); the
    # float build gives them angles in [-pi, pi] only (the heading wrapped, the errors too)
    calls["__ieee754_rem_pio2f"] = [c for c in calls["__ieee754_rem_pio2f"]
                                    if c != "__kernel_rem_pio2f"]
    reachable_stack, reachable_path = worst("syn_step")
    lib = {name: text_size(M4 / f"{name}.o") for name in ("syn_controller", "syn_config")}
    with_syn, without = text_size(M4 / "image-DWITH_SYN.elf"), text_size(M4 / "image.elf")
    report = {
        "controller_text_bytes": lib["syn_controller"] + lib["syn_config"],
        "syn_step_frame_bytes": su["syn_step"],
        "image_added_text_bytes": with_syn - without,
        "stack_worst_bytes": stack,
        "stack_worst_path": path,
        "stack_reachable_bytes": reachable_stack,
        "stack_reachable_path": reachable_path,
    }
    (M4 / "report.json").write_text(json.dumps(report, indent=1) + "\n")
    print(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
