"""Whether bfloat16 autocast pays on this CPU (shared by the joint and shape flow trainers).

bf16 autocast on a CPU is about 2x faster where the CPU has native bfloat16 (AVX512-BF16 or AMX) and
many times slower where it is emulated: on a Xeon without them an epoch of the joint flow network
did not finish in 10 minutes (it took ~80 s in float32). `--amp auto` (the default) turns it on only
with native support.
"""

from __future__ import annotations


def native_bf16() -> bool:
    """True if /proc/cpuinfo lists avx512_bf16 or amx_bf16 (Linux; False where it cannot be read)."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            flags = set(f.read().split())
    except OSError:
        return False
    return bool(flags & {"avx512_bf16", "amx_bf16"})


def resolve(amp: str) -> str:
    """'bf16' or 'off' for an --amp choice of 'auto', 'bf16' or 'off'."""
    if amp == "auto":
        return "bf16" if native_bf16() else "off"
    return amp
