"""Addresses for an exported A2L from the linked ECU image (``boomtool a2l-link``).

The export writes every address as 0x0 and names each object's symbol (``SYMBOL_LINK "name"
offset``). After linking, this fills in, from the ELF's symbol table (``nm``, binutils): each
CHARACTERISTIC's and MEASUREMENT's address (symbol + offset), ``ADDR_EPK`` (the EPK string's
symbol) and the two MEMORY_SEGMENTs (the calibration data: from the lowest to the end of the
highest calibratable symbol; the measurement variables likewise). An object whose symbol the ELF
lacks (optimised away, not linked) is an error naming it: a half-addressed A2L would let a
calibration tool write to 0x0.
"""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

from boomtool.core.errors import ExportError

_BLOCK = re.compile(r"(/begin (CHARACTERISTIC|MEASUREMENT) (\S+).*?/end \2)", re.S)
_LINK = re.compile(r'SYMBOL_LINK "([^"]+)" (\d+)')


def elf_symbols(elf: Path) -> dict[str, tuple[int, int]]:
    """{symbol: (address, size)} of the ELF's defined data symbols (``nm -S``)."""
    nm = shutil.which("nm")
    if nm is None:
        raise ExportError("nm (binutils) is needed to read the ELF's symbols: apt-get install "
                          "binutils")
    done = subprocess.run([nm, "-S", "--defined-only", str(elf)], capture_output=True,
                          text=True)
    if done.returncode != 0:
        raise ExportError(f"{elf}: not an ELF nm can read: {done.stderr.strip()[:300]}")
    out: dict[str, tuple[int, int]] = {}
    for line in done.stdout.splitlines():
        parts = line.split()
        if len(parts) == 4:
            address, size, _, name = parts
            out[name] = (int(address, 16), int(size, 16))
    return out


def link_a2l(text: str, symbols: dict[str, tuple[int, int]], prefix: str) -> str:
    """``text`` (an exported A2L) with every address filled from ``symbols``
    (:func:`elf_symbols`); ExportError naming the objects whose symbol is missing."""
    missing: list[str] = []
    cal: list[tuple[int, int]] = []
    ram: list[tuple[int, int]] = []

    def fill(match: re.Match) -> str:
        block, kind, name = match.group(1), match.group(2), match.group(3)
        link = _LINK.search(block)
        if link is None or link.group(1) not in symbols:
            missing.append(f"{name} ({link.group(1) if link else 'no SYMBOL_LINK'})")
            return block
        address, size = symbols[link.group(1)]
        (ram if kind == "MEASUREMENT" else cal).append((address, address + size))
        at = f"0x{address + int(link.group(2)):X}"
        if kind == "MEASUREMENT":
            return block.replace("ECU_ADDRESS 0x0", f"ECU_ADDRESS {at}", 1)
        return re.sub(r"\b(MAP|VALUE|CURVE) 0x0\b", lambda m: f"{m.group(1)} {at}", block,
                      count=1)

    out = _BLOCK.sub(fill, text)
    if missing:
        raise ExportError(f"the ELF lacks the symbols of {len(missing)} A2L object(s): "
                          f"{', '.join(missing[:5])}; are the calibration data "
                          f"({prefix}_data.c) and {prefix}.c linked, and kept (no link-time "
                          f"garbage collection of them)?")
    epk = symbols.get(f"{prefix}_epk")
    if epk is None:
        raise ExportError(f"the ELF has no symbol {prefix}_epk (the EPK string)")
    cal.append((epk[0], epk[0] + epk[1]))
    out = out.replace("ADDR_EPK 0x0", f"ADDR_EPK 0x{epk[0]:X}", 1)
    for tag, spans in (("DATA FLASH INTERN", cal), ("VARIABLES RAM INTERN", ram)):
        if spans:
            start = min(a for a, _ in spans)
            size = max(b for _, b in spans) - start
            out = re.sub(rf"{tag} 0x0 \d+", f"{tag} 0x{start:X} {size}", out, count=1)
    return out


def a2l_prefix(text: str) -> str:
    """The package prefix an exported A2L was written for (its ``CAL_<prefix>`` segment)."""
    match = re.search(r"MEMORY_SEGMENT CAL_(\w+)", text)
    if match is None:
        raise ExportError("not an A2L boomtool wrote with --a2l (no CAL_<prefix> memory segment)")
    return match.group(1)
