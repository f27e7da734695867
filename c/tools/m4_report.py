"""The Cortex-M4F report (make -C c cortex-m4f): code size and worst-case stack of syn_step.

Reads the image with the controller (bench/m4_image.c) and the one without, the library's
-fstack-usage files, and the image's disassembly: each function's frame is what its prologue
reserves (push/stmdb: 4 bytes a register, vpush: 8 a double register, sub sp: the amount;
for the library's own functions, -fstack-usage's figure), and the worst stack of syn_step is
the heaviest path of its call graph (`bl` targets), newlib's libm included; the reachable
worst case leaves out the large-angle reduction the float build never calls. The per-kind table
(the kinds given after the prefix): each image with the library built for one kind
(-DSYN_KINDS_ENABLED) or all, at -Os and -O2 with newlib nano and --gc-sections: the text and
data it adds, the worst stack of syn_init and syn_step over their call graphs, the libm functions
linked. Writes build/m4/report.json and prints it. Standard library only (python3).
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


def sizes(path: Path) -> tuple[int, int]:
    """(text, data) of an image, bytes."""
    out = subprocess.run([PREFIX + "size", str(path)], capture_output=True, text=True,
                         check=True).stdout
    text, data = out.splitlines()[-1].split()[:2]
    return int(text), int(data)


def call_graph(elf: Path, su: dict[str, int]):
    """(each function's frame, each function's callees) of an image."""
    body = functions(elf)
    frames = {name: su.get(name, frame(ins)) for name, ins in body.items()}
    # calls: bl, and branches to another function's start (tail calls, counted as calls: an
    # over-estimate, since a tail call frees its caller's frame first)
    call = re.compile(r"(bl|b(\.w)?)\s+[0-9a-f]+ <([^>+]+)>$")
    calls = {name: sorted({m.group(3) for ins in ins_list if (m := call.match(ins))} - {name})
             for name, ins_list in body.items()}
    return frames, calls


def worst(frames, calls, name: str, seen: tuple = ()) -> tuple[int, list[str]]:
    """The heaviest path of the call graph from `name`: (bytes, the functions)."""
    best = (0, [])
    for callee in calls.get(name, []):
        if callee in seen:
            continue
        best = max(best, worst(frames, calls, callee, (*seen, name)))
    return frames.get(name, 0) + best[0], [name, *best[1]]


LIBM = ("sinf", "cosf", "__kernel_rem_pio2f", "tanhf", "expm1f", "floorf")


def kind_row(kind: str, opt: str) -> dict:
    """One row of the per-kind table: the image of bench/m4_image.c with the library built
    for `kind` alone (or "all"), against the image without the controller."""
    elf = M4 / f"kind-{kind}{opt}.elf"
    text, data = sizes(elf)
    text0, data0 = sizes(M4 / f"kind-none{opt}.elf")
    frames, calls = call_graph(elf, {})
    stack = max(worst(frames, calls, "syn_step"), worst(frames, calls, "syn_init"))
    return {"kinds": kind.removeprefix("SYN_KIND_").lower(), "opt": opt,
            "added_text_data_bytes": text + data - text0 - data0,
            "stack_worst_bytes": stack[0], "stack_worst_path": stack[1],
            "libm": [f for f in LIBM if f in frames]}


def main() -> None:
    su = {}
    for f in M4.glob("*.su"):
        for line in f.read_text().splitlines():
            name, size, _ = line.rsplit("\t", 2)
            su[name.rsplit(":", 1)[-1]] = int(size)
    frames, calls = call_graph(M4 / "image-DWITH_SYN.elf", su)
    stack, path = worst(frames, calls, "syn_step")
    # newlib's sinf/cosf reach __kernel_rem_pio2f only for |angle| >= 2^7 pi/2 (~201 rad); the
    # float build calls no libm sine or cosine (its own, syn_math.h), so there is none here
    if "__ieee754_rem_pio2f" in calls:
        calls["__ieee754_rem_pio2f"] = [c for c in calls["__ieee754_rem_pio2f"]
                                        if c != "__kernel_rem_pio2f"]
    reachable_stack, reachable_path = worst(frames, calls, "syn_step")
    lib = {name: text_size(M4 / f"{name}.o") for name in ("syn_controller", "syn_config")}
    with_syn, without = text_size(M4 / "image-DWITH_SYN.elf"), text_size(M4 / "image.elf")
    kinds = sys.argv[3:]
    report = {
        "controller_text_bytes": lib["syn_controller"] + lib["syn_config"],
        "syn_step_frame_bytes": su["syn_step"],
        "image_added_text_bytes": with_syn - without,
        "stack_worst_bytes": stack,
        "stack_worst_path": path,
        "stack_reachable_bytes": reachable_stack,
        "stack_reachable_path": reachable_path,
        "per_kind": [kind_row(k, opt) for opt in ("-Os", "-O2") for k in ("all", *kinds)],
    }
    (M4 / "report.json").write_text(json.dumps(report, indent=1) + "\n")
    print(json.dumps({k: v for k, v in report.items() if k != "per_kind"}, indent=1))
    print("kinds linked               opt  added text+data [B]  worst stack [B]  libm")
    for row in report["per_kind"]:
        print(f"{row['kinds']:<26} {row['opt']}  {row['added_text_data_bytes']:>19}  "
              f"{row['stack_worst_bytes']:>15}  {' '.join(row['libm'])}")


if __name__ == "__main__":
    main()
